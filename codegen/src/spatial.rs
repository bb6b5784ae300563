//! The spatial (curvilinear) formulation: a time-domain [`ModelIr`] rewritten
//! with the arc length `s` along a track as its independent variable.
//!
//! The model keeps its equations; only its pose changes. The global position
//! `(X, Y)` and heading `psi` are replaced by the lateral offset `w` (positive
//! to the left of the centre line), the heading relative to the centre line
//! `xi = psi - psi_s(s)`, and the time `time`, integrated along `s`. With the
//! centre-line point `p_s(s)`, heading `psi_s(s)` and curvature `kappa(s)`:
//!
//! ```text
//! X = p_x(s) - w sin psi_s          Y = p_y(s) + w cos psi_s          psi = psi_s + xi
//! sdot (1 - w kappa) = Xdot cos psi_s + Ydot sin psi_s                 (ds/dt)
//! w'    sdot = -Xdot sin psi_s + Ydot cos psi_s
//! xi'   sdot = psidot - kappa sdot
//! time' sdot = 1
//! der(x) = x' sdot                  for every other state x
//! ```
//!
//! where `'` is `d/ds`, and `Xdot`, `Ydot`, `psidot` (the model's own
//! `der(X)`, `der(Y)`, `der(psi)`) and `sdot` become algebraic unknowns, so
//! that any implicit model transforms without solving its equations.
//! Every residual stays polynomial in `sdot`, and every derivative of the
//! result is exact and symbolic as before. Objective integrands `L` become
//! `L time'` (`integral L dt = integral L dt/ds ds`). The centre-line values
//! at a point (`track_kappa`, `track_psi`, `track_x`, `track_y`) are inputs,
//! appended as controls that the transcription holds at the track's values;
//! `X`, `Y` and `psi` are added as outputs. `sdot` is bounded below by 5 %
//! of the model's speed nominal: the car moves forward along the track,
//! and the transformed equations stay regular.
//!
//! This pass reads and writes only [`ModelIr`]: it knows nothing of the
//! language, of tracks or of the solver.

use std::borrow::Cow;
use std::fmt;

use vdm_model::{VarInfo, VarKind};

use crate::dag::{Dag, ExprId, Node};
use crate::ir::{ModelIr, OutputIr, RowIr};

/// The names of the pose of a time-domain model.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Pose {
    /// The state of the global X coordinate (m).
    pub x: String,
    /// The state of the global Y coordinate (m).
    pub y: String,
    /// The state of the heading from the X axis (rad).
    pub heading: String,
}

impl Default for Pose {
    fn default() -> Self {
        Pose {
            x: "X".into(),
            y: "Y".into(),
            heading: "psi".into(),
        }
    }
}

/// Names the spatial model introduces, in the order they are appended.
pub mod names {
    /// Lateral offset from the centre line (state, m, positive left).
    pub const OFFSET: &str = "w";
    /// Heading relative to the centre line (state, rad).
    pub const REL_HEADING: &str = "xi";
    /// Time (state, s).
    pub const TIME: &str = "time";
    /// `ds/dt` (algebraic, m/s).
    pub const SDOT: &str = "sdot";
    /// Curvature of the centre line (held input, 1/m).
    pub const KAPPA: &str = "track_kappa";
    /// Heading of the centre line (held input, rad).
    pub const PSI: &str = "track_psi";
    /// X of the centre-line point (held input, m).
    pub const PX: &str = "track_x";
    /// Y of the centre-line point (held input, m).
    pub const PY: &str = "track_y";
    /// The held inputs, in order.
    pub const INPUTS: [&str; 4] = [KAPPA, PSI, PX, PY];
}

/// Why a model has no spatial form.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialError {
    /// The model.
    pub model: String,
    /// What is missing or clashes.
    pub message: String,
}

impl fmt::Display for SpatialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "model `{}` has no spatial form: {}",
            self.model, self.message
        )
    }
}

impl std::error::Error for SpatialError {}

/// The name of the spatial form of model `model`.
pub fn spatial_name(model: &str) -> String {
    format!("{model}_spatial")
}

fn var(name: &str, unit: &str, kind: VarKind, nominal: f64, description: &str) -> VarInfo {
    let mut v = VarInfo::new(name.to_string(), kind);
    v.unit = Cow::Owned(unit.to_string());
    v.nominal = nominal;
    v.description = Cow::Owned(description.to_string());
    v
}

/// The spatial form of the time-domain model `ir` (see the module docs).
pub fn to_spatial(ir: &ModelIr, pose: &Pose) -> Result<ModelIr, SpatialError> {
    let err = |m: String| SpatialError {
        model: ir.name.clone(),
        message: m,
    };
    let n_x = ir.vars.iter().filter(|v| v.kind == VarKind::State).count();
    let n_z = ir
        .vars
        .iter()
        .filter(|v| v.kind == VarKind::Algebraic)
        .count();
    let state = |name: &str| {
        ir.vars[n_x..2 * n_x]
            .iter()
            .position(|v| v.name == name)
            .ok_or_else(|| err(format!("it has no state `{name}`")))
    };
    let (ix, iy, ipsi) = (state(&pose.x)?, state(&pose.y)?, state(&pose.heading)?);
    let introduced = [
        names::OFFSET,
        names::REL_HEADING,
        names::TIME,
        "Xdot",
        "Ydot",
        "psidot",
        names::SDOT,
    ];
    for n in introduced.iter().chain(names::INPUTS.iter()) {
        if ir.vars.iter().any(|v| v.name == *n) || ir.outputs.iter().any(|o| o.name == *n) {
            return Err(err(format!(
                "`{n}` is a name of the spatial formulation; rename the model's `{n}`"
            )));
        }
    }
    for n in [&pose.x, &pose.y, &pose.heading] {
        if ir.outputs.iter().any(|o| &o.name == n) {
            return Err(err(format!("it has an output named `{n}`")));
        }
    }
    let speed_nominal = ir.vars[n_x..2 * n_x]
        .iter()
        .filter(|v| v.unit == "m/s")
        .map(|v| v.nominal)
        .fold(f64::NAN, f64::max);
    let speed_nominal = if speed_nominal.is_finite() {
        speed_nominal
    } else {
        10.0
    };
    // The kept states, then w, xi, time.
    let kept: Vec<usize> = (0..n_x)
        .filter(|&i| i != ix && i != iy && i != ipsi)
        .collect();
    let mut states: Vec<VarInfo> = kept.iter().map(|&i| ir.vars[n_x + i].clone()).collect();
    let heading = &ir.vars[n_x + ipsi];
    states.push(var(
        names::OFFSET,
        "m",
        VarKind::State,
        1.0,
        "lateral offset from the centre line (left positive)",
    ));
    let mut xi = var(
        names::REL_HEADING,
        heading.unit.as_ref(),
        VarKind::State,
        heading.nominal,
        "heading relative to the centre line",
    );
    xi.lower = f64::NEG_INFINITY;
    states.push(xi);
    states.push(var(
        names::TIME,
        "s",
        VarKind::State,
        10.0,
        "time along the track",
    ));
    let mut vars: Vec<VarInfo> = states
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let unit = if s.unit.is_empty() {
                "1/m".to_string()
            } else {
                format!("{}/m", s.unit)
            };
            var(
                &format!("der({})", s.name),
                &unit,
                VarKind::Derivative { state: i as u32 },
                s.nominal / speed_nominal,
                "",
            )
        })
        .collect();
    vars.extend(states);
    vars.extend(ir.vars[2 * n_x..2 * n_x + n_z].iter().cloned());
    let dot = |name: &str, of: &VarInfo| {
        let mut v = var(
            name,
            &format!("{}/s", of.unit),
            VarKind::Algebraic,
            if of.unit == "m" { speed_nominal } else { 1.0 },
            &format!("time derivative of {}", of.name),
        );
        v.start = 0.0;
        v
    };
    vars.push(dot("Xdot", &ir.vars[n_x + ix]));
    vars.push(dot("Ydot", &ir.vars[n_x + iy]));
    vars.push(dot("psidot", heading));
    let mut sdot = var(
        names::SDOT,
        "m/s",
        VarKind::Algebraic,
        speed_nominal,
        "speed along the centre line, ds/dt",
    );
    sdot.lower = 0.05 * speed_nominal;
    sdot.start = speed_nominal;
    vars.push(sdot);
    vars.extend(ir.vars[2 * n_x + n_z..].iter().cloned());
    let n_u_old = ir.vars.len() - 2 * n_x - n_z;
    for (n, unit, d) in [
        (names::KAPPA, "1/m", "curvature of the centre line"),
        (names::PSI, "rad", "heading of the centre line"),
        (names::PX, "m", "X of the centre line"),
        (names::PY, "m", "Y of the centre line"),
    ] {
        vars.push(var(n, unit, VarKind::Control, 1.0, d));
    }

    // New indices.
    let nz_new = n_z + 4;
    let new_der = |k: usize| k as u32;
    let new_state = |k: usize| (n_x + k) as u32;
    let z0 = 2 * n_x;
    let u0 = 2 * n_x + nz_new;
    let (w_k, xi_k, t_k) = (n_x - 3, n_x - 2, n_x - 1);
    let mut dag = Dag::new();
    let v_w = dag.var(new_state(w_k));
    let v_xi = dag.var(new_state(xi_k));
    let d_w = dag.var(new_der(w_k));
    let d_xi = dag.var(new_der(xi_k));
    let d_t = dag.var(new_der(t_k));
    let xdot = dag.var(z0 as u32 + n_z as u32);
    let ydot = dag.var(z0 as u32 + n_z as u32 + 1);
    let psidot = dag.var(z0 as u32 + n_z as u32 + 2);
    let v_sdot = dag.var(z0 as u32 + n_z as u32 + 3);
    let kappa = dag.var((u0 + n_u_old) as u32);
    let psi_s = dag.var((u0 + n_u_old + 1) as u32);
    let px = dag.var((u0 + n_u_old + 2) as u32);
    let py = dag.var((u0 + n_u_old + 3) as u32);
    let (sin_s, cos_s) = (dag.sin(psi_s), dag.cos(psi_s));
    let x_expr = {
        let t = dag.mul(v_w, sin_s);
        dag.sub(px, t)
    };
    let y_expr = {
        let t = dag.mul(v_w, cos_s);
        dag.add(py, t)
    };
    let psi_expr = dag.add(psi_s, v_xi);

    // The old variables as expressions of the new ones.
    let mut old_var: Vec<ExprId> = Vec::with_capacity(ir.vars.len());
    for i in 0..ir.vars.len() {
        let e = if i < n_x {
            if i == ix {
                xdot
            } else if i == iy {
                ydot
            } else if i == ipsi {
                psidot
            } else {
                let k = kept.iter().position(|&j| j == i).unwrap_or(0);
                let d = dag.var(new_der(k));
                dag.mul(d, v_sdot)
            }
        } else if i < 2 * n_x {
            let s = i - n_x;
            if s == ix {
                x_expr
            } else if s == iy {
                y_expr
            } else if s == ipsi {
                psi_expr
            } else {
                let k = kept.iter().position(|&j| j == s).unwrap_or(0);
                dag.var(new_state(k))
            }
        } else if i < 2 * n_x + n_z {
            dag.var(i as u32)
        } else {
            dag.var((u0 + i - (2 * n_x + n_z)) as u32)
        };
        old_var.push(e);
    }
    let mut map: Vec<ExprId> = Vec::with_capacity(ir.dag.len());
    for node in ir.dag.nodes() {
        let id = match *node {
            Node::Const(bits) => dag.constant(f64::from_bits(bits)),
            Node::Var(i) => old_var[i as usize],
            Node::Param(i) => dag.param(i),
            Node::Lambda(_) => return Err(err("a multiplier in a model expression".into())),
            Node::Unary(op, a) => dag.unary(op, map[a.index()]),
            Node::Binary(op, a, b) => dag.binary(op, map[a.index()], map[b.index()]),
            Node::PowI(a, n) => dag.powi(map[a.index()], n),
            Node::Ternary(op, a, b, c) => {
                dag.ternary(op, map[a.index()], map[b.index()], map[c.index()])
            }
        };
        map.push(id);
    }
    let mut out = ModelIr::new(spatial_name(&ir.name));
    out.vars = vars;
    out.params = ir.params.clone();
    for r in &ir.equations {
        out.equations.push(RowIr {
            expr: map[r.expr.index()],
            ..r.clone()
        });
    }
    // sdot (1 - w kappa) - (Xdot cos psi_s + Ydot sin psi_s) = 0
    let one = dag.constant(1.0);
    let wk = dag.mul(v_w, kappa);
    let lever = dag.sub(one, wk);
    let lhs = dag.mul(v_sdot, lever);
    let a = dag.mul(xdot, cos_s);
    let b = dag.mul(ydot, sin_s);
    let vt = dag.add(a, b);
    let r_sdot = dag.sub(lhs, vt);
    // w' sdot - (-Xdot sin psi_s + Ydot cos psi_s) = 0
    let a = dag.mul(ydot, cos_s);
    let b = dag.mul(xdot, sin_s);
    let vn = dag.sub(a, b);
    let lhs = dag.mul(d_w, v_sdot);
    let r_w = dag.sub(lhs, vn);
    // xi' sdot - (psidot - kappa sdot) = 0
    let lhs = dag.mul(d_xi, v_sdot);
    let ks = dag.mul(kappa, v_sdot);
    let rhs = dag.sub(psidot, ks);
    let r_xi = dag.sub(lhs, rhs);
    // time' sdot - 1 = 0
    let lhs = dag.mul(d_t, v_sdot);
    let r_t = dag.sub(lhs, one);
    let row = |name: &str, expr: ExprId, unit: &str, nominal: f64| {
        let mut r = RowIr::new(name, expr);
        r.unit = unit.into();
        r.nominal = nominal;
        r
    };
    out.equations
        .push(row("spatial_sdot", r_sdot, "m/s", speed_nominal));
    out.equations.push(row("spatial_w", r_w, "m/s", 1.0));
    out.equations.push(row("spatial_xi", r_xi, "rad/s", 1.0));
    out.equations.push(row("spatial_time", r_t, "1", 1.0));
    for c in &ir.constraints {
        let mut c = c.clone();
        c.expr = map[c.expr.index()];
        out.constraints.push(c);
    }
    for r in &ir.objectives {
        let e = dag.mul(map[r.expr.index()], d_t);
        let mut r = r.clone();
        r.expr = e;
        out.objectives.push(r);
    }
    for o in &ir.outputs {
        let mut o = o.clone();
        o.expr = map[o.expr.index()];
        out.outputs.push(o);
    }
    for (name, e, src) in [
        (&pose.x, x_expr, ix),
        (&pose.y, y_expr, iy),
        (&pose.heading, psi_expr, ipsi),
    ] {
        let info = &ir.vars[n_x + src];
        let mut o = OutputIr::new(name.clone(), e);
        o.unit = info.unit.to_string();
        o.description = info.description.to_string();
        out.outputs.push(o);
    }
    out.dag = dag;
    Ok(out)
}
