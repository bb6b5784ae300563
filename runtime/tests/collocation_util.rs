//! Small dense test models for the collocation tests: a model is one generic
//! row function written once; its exact first and second derivatives come from
//! hyper-dual numbers (forward mode, exact to rounding — no finite differences),
//! with respect to the variables and to the parameters alike.
#![allow(dead_code)]

use std::ops::{Add, Div, Mul, Neg, Sub};

use vdm_runtime::collocation::{Condition, HeldControl, ObjectiveTerm, OcpSpec, Scheme, TrackSpec};
use vdm_runtime::model::{
    check_len, Arg, EvalError, Model, ModelInfo, OutputInfo, ParamInfo, RowInfo, RowKind, VarInfo,
    VarKind,
};
use vdm_runtime::track::{Piece, Track, TrackDef};

/// A hyper-dual number `v + a e1 + b e2 + ab e1 e2` (e1^2 = e2^2 = 0).
#[derive(Clone, Copy, Debug, Default)]
pub struct Hd {
    pub v: f64,
    pub a: f64,
    pub b: f64,
    pub ab: f64,
}

pub fn c(v: f64) -> Hd {
    Hd { v, ..Hd::default() }
}

impl Add for Hd {
    type Output = Hd;
    fn add(self, o: Hd) -> Hd {
        Hd {
            v: self.v + o.v,
            a: self.a + o.a,
            b: self.b + o.b,
            ab: self.ab + o.ab,
        }
    }
}
impl Sub for Hd {
    type Output = Hd;
    fn sub(self, o: Hd) -> Hd {
        Hd {
            v: self.v - o.v,
            a: self.a - o.a,
            b: self.b - o.b,
            ab: self.ab - o.ab,
        }
    }
}
impl Mul for Hd {
    type Output = Hd;
    fn mul(self, o: Hd) -> Hd {
        Hd {
            v: self.v * o.v,
            a: self.a * o.v + self.v * o.a,
            b: self.b * o.v + self.v * o.b,
            ab: self.ab * o.v + self.a * o.b + self.b * o.a + self.v * o.ab,
        }
    }
}
impl Div for Hd {
    type Output = Hd;
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Hd) -> Hd {
        self * o.recip()
    }
}
impl Neg for Hd {
    type Output = Hd;
    fn neg(self) -> Hd {
        c(0.0) - self
    }
}
impl Add<f64> for Hd {
    type Output = Hd;
    fn add(self, o: f64) -> Hd {
        self + c(o)
    }
}
impl Sub<f64> for Hd {
    type Output = Hd;
    fn sub(self, o: f64) -> Hd {
        self - c(o)
    }
}
impl Mul<f64> for Hd {
    type Output = Hd;
    fn mul(self, o: f64) -> Hd {
        Hd {
            v: self.v * o,
            a: self.a * o,
            b: self.b * o,
            ab: self.ab * o,
        }
    }
}

impl Hd {
    /// Applies a scalar function with value `f0`, first `f1` and second derivative `f2`.
    fn chain(self, f0: f64, f1: f64, f2: f64) -> Hd {
        Hd {
            v: f0,
            a: f1 * self.a,
            b: f1 * self.b,
            ab: f1 * self.ab + f2 * self.a * self.b,
        }
    }
    pub fn sin(self) -> Hd {
        self.chain(self.v.sin(), self.v.cos(), -self.v.sin())
    }
    pub fn cos(self) -> Hd {
        self.chain(self.v.cos(), -self.v.sin(), -self.v.cos())
    }
    pub fn recip(self) -> Hd {
        let r = 1.0 / self.v;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }
    pub fn sq(self) -> Hd {
        self * self
    }
}

/// A row function: `rows(v, p)` in the model's row order (parameters are
/// hyper-dual too, for the parameter derivatives).
pub type Rows = fn(&[Hd], &[Hd]) -> Vec<Hd>;

/// A model defined by a row function, with patterns found by probing at random points.
pub struct TestModel {
    pub info: ModelInfo,
    rows: Rows,
    jpat: Vec<(u32, u32)>,
    hpat: Vec<(u32, u32)>,
    pjpat: Vec<(u32, u32)>,
    mhpat: Vec<(u32, u32)>,
}

/// Names and kinds for `v`: derivatives, states, algebraics, controls.
pub fn vars(states: &[&str], alg: &[&str], controls: &[&str]) -> Vec<VarInfo> {
    let mut v = Vec::new();
    for (i, s) in states.iter().enumerate() {
        v.push(VarInfo::new(
            format!("der({s})"),
            VarKind::Derivative { state: i as u32 },
        ));
    }
    for s in states {
        v.push(VarInfo::new(s.to_string(), VarKind::State));
    }
    for s in alg {
        v.push(VarInfo::new(s.to_string(), VarKind::Algebraic));
    }
    for s in controls {
        v.push(VarInfo::new(s.to_string(), VarKind::Control));
    }
    v
}

pub fn eq(name: &str) -> RowInfo {
    RowInfo::new(name.to_string(), RowKind::Equation)
}
pub fn con(name: &str, lower: f64, upper: f64) -> RowInfo {
    RowInfo::new(name.to_string(), RowKind::Constraint { lower, upper })
}
pub fn obj(name: &str) -> RowInfo {
    RowInfo::new(name.to_string(), RowKind::Objective)
}

/// A pseudo-random sequence in [0, 1) (deterministic).
pub struct Lcg(pub u64);
impl Lcg {
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

impl TestModel {
    /// A model named `name` with the given dimensions and rows.
    pub fn new(
        name: &str,
        (n_x, n_z, n_u): (usize, usize, usize),
        vars: Vec<VarInfo>,
        rows_info: Vec<RowInfo>,
        params: Vec<ParamInfo>,
        rows: Rows,
    ) -> TestModel {
        let n_con = rows_info
            .iter()
            .filter(|r| matches!(r.kind, RowKind::Constraint { .. }))
            .count();
        let n_obj = rows_info
            .iter()
            .filter(|r| matches!(r.kind, RowKind::Objective))
            .count();
        let info = ModelInfo {
            name: name.to_string().into(),
            n_x,
            n_z,
            n_u,
            n_con,
            n_obj,
            vars: vars.into(),
            params: params.into(),
            rows: rows_info.into(),
            outputs: vec![OutputInfo {
                name: "out_sum".into(),
                unit: "".into(),
                description: "".into(),
            }]
            .into(),
        };
        let mut m = TestModel {
            info,
            rows,
            jpat: Vec::new(),
            hpat: Vec::new(),
            pjpat: Vec::new(),
            mhpat: Vec::new(),
        };
        let nv = m.info.n_v();
        let nr = m.info.n_rows();
        let p = m.info.default_params();
        let mut rng = Lcg(7);
        let mut jnz = vec![false; nr * nv];
        let mut hnz = vec![false; nv * nv];
        let np = p.len();
        let (mut pjnz, mut mhnz) = (vec![false; nr * np], vec![false; nv * np]);
        for _ in 0..4 {
            let v: Vec<f64> = (0..nv).map(|_| 0.5 + rng.uniform()).collect();
            let lam: Vec<f64> = (0..nr).map(|_| 0.5 + rng.uniform()).collect();
            let (j, h) = m.dense(&v, &p, &lam);
            for k in 0..nr * nv {
                jnz[k] |= j[k] != 0.0;
            }
            for k in 0..nv * nv {
                hnz[k] |= h[k] != 0.0;
            }
            let (pj, mh) = m.dense_params(&v, &p, &lam);
            for k in 0..nr * np {
                pjnz[k] |= pj[k] != 0.0;
            }
            for k in 0..nv * np {
                mhnz[k] |= mh[k] != 0.0;
            }
        }
        let pairs = |n: usize, nz: &[bool]| -> Vec<(u32, u32)> {
            (0..n)
                .flat_map(|r| (0..np).map(move |c| (r, c)))
                .filter(|&(r, c)| nz[r * np + c])
                .map(|(r, c)| (r as u32, c as u32))
                .collect()
        };
        m.pjpat = pairs(nr, &pjnz);
        m.mhpat = pairs(nv, &mhnz);
        m.jpat = (0..nr)
            .flat_map(|r| (0..nv).map(move |c| (r, c)))
            .filter(|&(r, c)| jnz[r * nv + c])
            .map(|(r, c)| (r as u32, c as u32))
            .collect();
        m.hpat = (0..nv)
            .flat_map(|r| (0..=r).map(move |c| (r, c)))
            .filter(|&(r, c)| hnz[r * nv + c])
            .map(|(r, c)| (r as u32, c as u32))
            .collect();
        m
    }

    /// The rows with the two hyper-dual directions `i` and `j`, indices into
    /// `[v; p]` (an index `n_v + k` is the parameter `p[k]`).
    fn eval(&self, v: &[f64], p: &[f64], i: Option<usize>, j: Option<usize>) -> Vec<Hd> {
        let mut x: Vec<Hd> = v
            .iter()
            .chain(p)
            .enumerate()
            .map(|(k, &val)| Hd {
                v: val,
                a: (Some(k) == i) as u8 as f64,
                b: (Some(k) == j) as u8 as f64,
                ab: 0.0,
            })
            .collect();
        let q = x.split_off(v.len());
        (self.rows)(&x, &q)
    }

    /// Dense parameter Jacobian (row-major, `n_rows x n_p`) and dense mixed
    /// Hessian of `lam . rows` (`n_v x n_p`).
    fn dense_params(&self, v: &[f64], p: &[f64], lam: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (nv, np, nr) = (v.len(), p.len(), lam.len());
        let mut pjac = vec![0.0; nr * np];
        let mut mixed = vec![0.0; nv * np];
        for j in 0..np {
            let r = self.eval(v, p, Some(nv + j), None);
            for k in 0..nr {
                pjac[k * np + j] = r[k].a;
            }
            for i in 0..nv {
                let r = self.eval(v, p, Some(i), Some(nv + j));
                mixed[i * np + j] = r.iter().zip(lam).map(|(x, l)| x.ab * l).sum();
            }
        }
        (pjac, mixed)
    }

    /// Dense Jacobian (row-major) and dense Hessian of `lam . rows`.
    fn dense(&self, v: &[f64], p: &[f64], lam: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (nv, nr) = (v.len(), lam.len());
        let mut jac = vec![0.0; nr * nv];
        let mut hess = vec![0.0; nv * nv];
        for i in 0..nv {
            let r = self.eval(v, p, Some(i), None);
            for k in 0..nr {
                jac[k * nv + i] = r[k].a;
            }
            for j in 0..=i {
                let r = self.eval(v, p, Some(i), Some(j));
                let s: f64 = r.iter().zip(lam).map(|(x, l)| x.ab * l).sum();
                hess[i * nv + j] = s;
                hess[j * nv + i] = s;
            }
        }
        (jac, hess)
    }

    fn check(&self, v: &[f64], p: &[f64]) -> Result<(), EvalError> {
        check_len(Arg::V, v, self.info.n_v())?;
        check_len(Arg::P, p, self.info.n_p())
    }
}

impl Model for TestModel {
    fn info(&self) -> &ModelInfo {
        &self.info
    }
    fn residual(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.check(v, p)?;
        check_len(Arg::Residual, out, self.info.n_rows())?;
        for (o, r) in out.iter_mut().zip(self.eval(v, p, None, None)) {
            *o = r.v;
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> &[(u32, u32)] {
        &self.jpat
    }
    fn jacobian(&self, v: &[f64], p: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        self.check(v, p)?;
        check_len(Arg::Jacobian, values, self.jpat.len())?;
        let nv = v.len();
        let cols: Vec<Vec<Hd>> = (0..nv).map(|i| self.eval(v, p, Some(i), None)).collect();
        for (k, &(r, c)) in self.jpat.iter().enumerate() {
            values[k] = cols[c as usize][r as usize].a;
        }
        Ok(())
    }
    fn hessian_pattern(&self) -> &[(u32, u32)] {
        &self.hpat
    }
    fn hessian(
        &self,
        v: &[f64],
        p: &[f64],
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        self.check(v, p)?;
        check_len(Arg::Lambda, lambda, self.info.n_rows())?;
        check_len(Arg::Hessian, values, self.hpat.len())?;
        for (k, &(i, j)) in self.hpat.iter().enumerate() {
            let r = self.eval(v, p, Some(i as usize), Some(j as usize));
            values[k] = r.iter().zip(lambda).map(|(x, l)| x.ab * l).sum();
        }
        Ok(())
    }
    fn param_jacobian_pattern(&self) -> &[(u32, u32)] {
        &self.pjpat
    }
    fn param_jacobian(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.check(v, p)?;
        check_len(Arg::ParamJacobian, out, self.pjpat.len())?;
        let nv = v.len();
        for (k, &(r, j)) in self.pjpat.iter().enumerate() {
            out[k] = self.eval(v, p, Some(nv + j as usize), None)[r as usize].a;
        }
        Ok(())
    }
    fn mixed_hessian_pattern(&self) -> &[(u32, u32)] {
        &self.mhpat
    }
    fn mixed_hessian(
        &self,
        v: &[f64],
        p: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        self.check(v, p)?;
        check_len(Arg::Lambda, lambda, self.info.n_rows())?;
        check_len(Arg::MixedHessian, out, self.mhpat.len())?;
        let nv = v.len();
        for (k, &(i, j)) in self.mhpat.iter().enumerate() {
            let r = self.eval(v, p, Some(i as usize), Some(nv + j as usize));
            out[k] = r.iter().zip(lambda).map(|(x, l)| x.ab * l).sum();
        }
        Ok(())
    }
    fn outputs(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.check(v, p)?;
        check_len(Arg::Outputs, out, 1)?;
        out[0] = v.iter().sum();
        Ok(())
    }
    fn evaluate(
        &self,
        v: &[f64],
        p: &[f64],
        residual: &mut [f64],
        jacobian: &mut [f64],
        hessian: Option<(&[f64], &mut [f64])>,
    ) -> Result<(), EvalError> {
        self.check(v, p)?;
        check_len(Arg::Residual, residual, self.info.n_rows())?;
        check_len(Arg::Jacobian, jacobian, self.jpat.len())?;
        if let Some((l, h)) = &hessian {
            check_len(Arg::Lambda, l, self.info.n_rows())?;
            check_len(Arg::Hessian, h, self.hpat.len())?;
        }
        self.residual(v, p, residual)?;
        self.jacobian(v, p, jacobian)?;
        if let Some((l, h)) = hessian {
            self.hessian(v, p, l, h)?;
        }
        Ok(())
    }
}

/// The double integrator: states `pos`, `vel`, control `u` in [-1, 1],
/// objective row `effort = u^2 / 2`.
pub fn double_integrator() -> TestModel {
    let mut v = vars(&["pos", "vel"], &[], &["u"]);
    v[4].lower = -1.0;
    v[4].upper = 1.0;
    fn rows(v: &[Hd], _p: &[Hd]) -> Vec<Hd> {
        vec![v[0] - v[3], v[1] - v[4], v[4].sq() * 0.5]
    }
    TestModel::new(
        "double_integrator",
        (2, 0, 1),
        v,
        vec![eq("kin"), eq("dyn"), obj("effort")],
        vec![],
        rows,
    )
}

/// Kinematic car: states X, Y, psi, v; algebraic ay = v^2 kap; controls acc, kap, gain (held).
pub fn car() -> TestModel {
    fn rows(v: &[Hd], p: &[Hd]) -> Vec<Hd> {
        let (x, y, psi, sp) = (v[4], v[5], v[6], v[7]);
        let ay = v[8];
        let (acc, kap, gain) = (v[9], v[10], v[11]);
        vec![
            v[0] - sp * psi.cos(),
            v[1] - sp * psi.sin(),
            v[2] - sp * kap,
            v[3] - acc * gain + sp.sq() * p[0],
            ay - sp.sq() * kap,
            ay.sq() + acc.sq(),
            acc.sq() + ay.sq() * 0.1 + x * y * 1e-3,
        ]
    }
    let mut v = vars(&["X", "Y", "psi", "v"], &["ay"], &["acc", "kap", "gain"]);
    let nominal = [
        10.0, 10.0, 0.5, 5.0, 50.0, 50.0, 1.0, 10.0, 10.0, 5.0, 0.05, 1.0,
    ];
    for (var, nom) in v.iter_mut().zip(nominal) {
        var.nominal = nom;
    }
    let mut rows_info = vec![
        eq("dX"),
        eq("dY"),
        eq("dpsi"),
        eq("dv"),
        eq("lat"),
        con("grip", 0.0, 100.0),
        obj("effort"),
    ];
    for (row, nom) in rows_info
        .iter_mut()
        .zip([10.0, 10.0, 0.5, 5.0, 10.0, 100.0, 100.0])
    {
        row.nominal = nom;
    }
    TestModel::new(
        "car",
        (4, 1, 3),
        v,
        rows_info,
        vec![ParamInfo::new("cd", "aero.cd", 0.01)],
        rows,
    )
}

/// The corner90 track of PROBLEMS.md (straight 50 m, left arc r = 20 m through 90 deg, straight 50 m).
pub fn corner90() -> Track {
    Track::new(TrackDef {
        start: [0.0, 0.0],
        heading: std::f64::consts::FRAC_PI_2,
        pieces: vec![
            Piece::Straight { length: 50.0 },
            Piece::Arc {
                radius: 20.0,
                angle: std::f64::consts::FRAC_PI_2,
            },
            Piece::Straight { length: 50.0 },
        ],
        width: 10.0,
        margin: 0.75,
    })
    .unwrap()
}

/// The car model's corner90 problem: minimum time from 10 m/s on the
/// outer edge, bounded acceleration and curvature, a curvature-rate penalty.
pub fn corner_spec(n: usize, scheme: Scheme) -> OcpSpec {
    let mut s = OcpSpec::new("car_corner90", n, scheme)
        .initial("s", Condition::Fixed(0.0))
        .initial("w", Condition::Fixed(-4.25))
        .initial("psi", Condition::Fixed(std::f64::consts::FRAC_PI_2))
        .initial("v", Condition::Fixed(10.0))
        .terminal("s", Condition::Fixed(corner90().length()))
        .bound("acc", -10.0, 5.0)
        .bound("kap", -0.2, 0.2)
        .hold("gain", HeldControl::Constant(1.0))
        .minimize(ObjectiveTerm::FinalTime { weight: 1.0 })
        .minimize(ObjectiveTerm::ControlRate {
            control: "kap".into(),
            weight: 1e-3,
        });
    s.track = Some(car_track());
    s
}

/// The car model on the corner90 track: positions X, Y, heading psi, speed v.
pub fn car_track() -> TrackSpec {
    TrackSpec {
        track: corner90(),
        x: "X".into(),
        y: "Y".into(),
        heading: Some("psi".into()),
        speed: Some("v".into()),
    }
}
