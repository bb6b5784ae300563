//! Where every unknown and every constraint row of the transcribed NLP lives,
//! and what the problem's names refer to.
//!
//! Variables, in order: states at every state node; `xdot` and `z` at every
//! collocation point; free controls at every control parameter; `s`, `w` at
//! every state node (with a track); `T` last (when free). Rows, in order: the
//! model's equations and path constraints at every point; the scheme's
//! relations; the track rows (two per state node); one row per fixed
//! boundary condition. Only index arithmetic and name lookup live here.

use crate::model::{ModelInfo, VarKind};

use super::error::OcpError;
use super::grid::Grid;
use super::spec::{FinalTime, OcpSpec};

/// What a name of the problem refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Target {
    /// State `i`.
    State(usize),
    /// Derivative of state `i`.
    Deriv(usize),
    /// Algebraic unknown `i`.
    Alg(usize),
    /// Control `i` of the model.
    Control(usize),
    /// Track arc length.
    S,
    /// Track lateral offset.
    W,
}

/// Sizes and offsets of the NLP.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    pub n_x: usize,
    pub n_z: usize,
    pub n_u: usize,
    pub n_v: usize,
    pub n_rows: usize,
    /// Model rows that are constraints (equations and path constraints).
    pub n_mc: usize,
    pub x_off: usize,
    pub pt_off: usize,
    pub u_off: usize,
    /// Free-control index of each model control (`None` when held).
    pub free_u: Vec<Option<usize>>,
    pub n_uf: usize,
    pub tr_off: Option<usize>,
    pub t_idx: Option<usize>,
    pub n: usize,
    pub rel_off: usize,
    pub tr_row_off: usize,
    pub bc_off: usize,
    pub n_sn: usize,
    pub n_pt: usize,
    pub n_cp: usize,
    pub intervals: usize,
}

impl Layout {
    /// The layout for `info` on `grid`; held controls are not unknowns.
    pub fn new(info: &ModelInfo, grid: &Grid, spec: &OcpSpec) -> Layout {
        let (n_x, n_z, n_u) = (info.n_x, info.n_z, info.n_u);
        let mut free_u = vec![None; n_u];
        let mut n_uf = 0;
        for (j, f) in free_u.iter_mut().enumerate() {
            let name = &info.vars[2 * n_x + n_z + j].name;
            let input = spec
                .spatial
                .as_ref()
                .is_some_and(|sp| sp.inputs.iter().any(|n| n == name.as_ref()));
            if !spec.held.contains_key(name.as_ref()) && !input {
                *f = Some(n_uf);
                n_uf += 1;
            }
        }
        let (n_sn, n_pt, n_cp) = (grid.n_sn(), grid.n_pt(), grid.n_cp());
        let x_off = 0;
        let pt_off = x_off + n_sn * n_x;
        let u_off = pt_off + n_pt * (n_x + n_z);
        let mut n = u_off + n_cp * n_uf;
        let tr_off = spec.track.as_ref().map(|_| {
            let o = n;
            n += 2 * n_sn;
            o
        });
        let t_idx = match spec.final_time {
            FinalTime::Fixed(_) => None,
            _ => {
                n += 1;
                Some(n - 1)
            }
        };
        let n_mc = info.n_eq() + info.n_con;
        let rel_off = n_pt * n_mc;
        let tr_row_off = rel_off + grid.relations.len() * n_x;
        let bc_off = tr_row_off + if tr_off.is_some() { 2 * n_sn } else { 0 };
        Layout {
            n_x,
            n_z,
            n_u,
            n_v: info.n_v(),
            n_rows: info.n_rows(),
            n_mc,
            x_off,
            pt_off,
            u_off,
            free_u,
            n_uf,
            tr_off,
            t_idx,
            n,
            rel_off,
            tr_row_off,
            bc_off,
            n_sn,
            n_pt,
            n_cp,
            intervals: grid.n,
        }
    }

    /// State `i` at state node `sn`.
    pub fn x(&self, sn: usize, i: usize) -> usize {
        self.x_off + sn * self.n_x + i
    }
    /// Derivative of state `i` at point `p`.
    pub fn xdot(&self, p: usize, i: usize) -> usize {
        self.pt_off + p * (self.n_x + self.n_z) + i
    }
    /// Algebraic unknown `i` at point `p`.
    pub fn z(&self, p: usize, i: usize) -> usize {
        self.pt_off + p * (self.n_x + self.n_z) + self.n_x + i
    }
    /// Free control `f` at control parameter `cp`.
    pub fn u(&self, cp: usize, f: usize) -> usize {
        self.u_off + cp * self.n_uf + f
    }
    /// Track arc length at state node `sn` (with a track).
    pub fn s(&self, sn: usize) -> Option<usize> {
        self.tr_off.map(|o| o + 2 * sn)
    }
    /// Track offset at state node `sn` (with a track).
    pub fn w(&self, sn: usize) -> Option<usize> {
        self.tr_off.map(|o| o + 2 * sn + 1)
    }
    /// First row of the model rows at point `p`.
    pub fn point_row(&self, p: usize) -> usize {
        p * self.n_mc
    }
    /// Row of relation `r` (global relation index) for state `i`.
    pub fn rel_row(&self, r: usize, i: usize) -> usize {
        self.rel_off + r * self.n_x + i
    }
    /// The two track rows of state node `sn`.
    pub fn track_rows(&self, sn: usize) -> (usize, usize) {
        (self.tr_row_off + 2 * sn, self.tr_row_off + 2 * sn + 1)
    }

    /// The stage of every NLP variable (see [`Grid::stages`]); the final
    /// time has none.
    pub fn stages(&self, grid: &Grid) -> Vec<Option<u32>> {
        let st = &grid.stages;
        let mut out = vec![None; self.n];
        for sn in 0..self.n_sn {
            for i in 0..self.n_x {
                out[self.x(sn, i)] = Some(st.sn[sn]);
            }
            for v in self.s(sn).into_iter().chain(self.w(sn)) {
                out[v] = Some(st.sn[sn]);
            }
        }
        for p in 0..self.n_pt {
            let first = self.xdot(p, 0);
            out[first..first + self.n_x + self.n_z].fill(Some(st.pt[p]));
        }
        for cp in 0..self.n_cp {
            for f in 0..self.n_uf {
                out[self.u(cp, f)] = Some(st.cp[cp]);
            }
        }
        out
    }

    /// The NLP variable a target takes at the start (`last = false`) or the end.
    /// `None` for a held control or a track variable without a track.
    pub fn boundary_var(&self, t: Target, last: bool) -> Option<usize> {
        let sn = if last { self.n_sn - 1 } else { 0 };
        let p = if last { self.n_pt - 1 } else { 0 };
        let cp = if last { self.n_cp - 1 } else { 0 };
        match t {
            Target::State(i) => Some(self.x(sn, i)),
            Target::Deriv(i) => Some(self.xdot(p, i)),
            Target::Alg(i) => Some(self.z(p, i)),
            Target::Control(j) => self.free_u[j].map(|f| self.u(cp, f)),
            Target::S => self.s(sn),
            Target::W => self.w(sn),
        }
    }

    /// Every NLP variable of a target, with the normalised time it stands for.
    pub fn instances(&self, t: Target, grid: &Grid) -> Vec<(usize, f64)> {
        match t {
            Target::State(i) => (0..self.n_sn)
                .map(|sn| (self.x(sn, i), grid.sn_tau[sn]))
                .collect(),
            Target::Deriv(i) => (0..self.n_pt)
                .map(|p| (self.xdot(p, i), grid.pt_tau[p]))
                .collect(),
            Target::Alg(i) => (0..self.n_pt)
                .map(|p| (self.z(p, i), grid.pt_tau[p]))
                .collect(),
            Target::Control(j) => match self.free_u[j] {
                Some(f) => (0..self.n_cp)
                    .map(|cp| (self.u(cp, f), grid.cp_tau[cp]))
                    .collect(),
                None => Vec::new(),
            },
            Target::S => (0..self.n_sn)
                .filter_map(|sn| self.s(sn).map(|g| (g, grid.sn_tau[sn])))
                .collect(),
            Target::W => (0..self.n_sn)
                .filter_map(|sn| self.w(sn).map(|g| (g, grid.sn_tau[sn])))
                .collect(),
        }
    }
}

/// Resolves a name of the problem: a model variable, or `s`/`w` with a track.
pub(crate) fn resolve(
    info: &ModelInfo,
    has_track: bool,
    context: &'static str,
    name: &str,
) -> Result<Target, OcpError> {
    if has_track && name == "s" {
        return Ok(Target::S);
    }
    if has_track && name == "w" {
        return Ok(Target::W);
    }
    let Some(i) = info.var_index(name) else {
        return Err(OcpError::UnknownVariable {
            context,
            name: name.to_string(),
        });
    };
    let (n_x, n_z) = (info.n_x, info.n_z);
    Ok(match info.vars[i].kind {
        VarKind::Derivative { .. } if i < n_x => Target::Deriv(i),
        VarKind::State if i >= n_x && i < 2 * n_x => Target::State(i - n_x),
        VarKind::Algebraic if i >= 2 * n_x && i < 2 * n_x + n_z => Target::Alg(i - 2 * n_x),
        VarKind::Control if i >= 2 * n_x + n_z => Target::Control(i - 2 * n_x - n_z),
        _ => {
            return Err(OcpError::BadModel(format!(
                "variable `{name}` is out of its place in v"
            )))
        }
    })
}

/// Index in `v` of a model target (`None` for `s` and `w`).
pub(crate) fn v_index(info: &ModelInfo, t: Target) -> Option<usize> {
    let (n_x, n_z) = (info.n_x, info.n_z);
    match t {
        Target::Deriv(i) => Some(i),
        Target::State(i) => Some(n_x + i),
        Target::Alg(i) => Some(2 * n_x + i),
        Target::Control(i) => Some(2 * n_x + n_z + i),
        Target::S | Target::W => None,
    }
}

/// Checks the model's metadata against its dimensions.
pub(crate) fn check_info(info: &ModelInfo) -> Result<(), OcpError> {
    if info.vars.len() != info.n_v() {
        return Err(OcpError::BadModel(format!(
            "{} variables listed, n_v = {}",
            info.vars.len(),
            info.n_v()
        )));
    }
    if info.rows.len() != info.n_rows() {
        return Err(OcpError::BadModel(format!(
            "{} rows listed, n_rows = {}",
            info.rows.len(),
            info.n_rows()
        )));
    }
    for (i, v) in info.vars.iter().enumerate() {
        if !(v.nominal.is_finite() && v.nominal > 0.0) {
            return Err(OcpError::BadModel(format!(
                "variable `{}` has nominal {}",
                v.name, v.nominal
            )));
        }
        if v.lower > v.upper || v.lower.is_nan() || v.upper.is_nan() {
            return Err(OcpError::BadModel(format!(
                "variable {i} `{}` has bounds [{}, {}]",
                v.name, v.lower, v.upper
            )));
        }
    }
    for r in info.rows.iter() {
        if !(r.nominal.is_finite() && r.nominal > 0.0) {
            return Err(OcpError::BadModel(format!(
                "row `{}` has nominal {}",
                r.name, r.nominal
            )));
        }
    }
    Ok(())
}
