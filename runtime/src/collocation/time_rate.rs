//! Control-rate penalties in the spatial formulation, weighted by time.
//!
//! `rate(u)` is `sum_q (u_{q+1} - u_q)^2 / dt_q` over consecutive control
//! values, `dt_q` the time between them. In time `dt_q = h` (times the
//! mesh's spacing); in the spatial formulation the time is a state, so
//! `dt_q` is a linear combination of the time state at the mesh nodes: for
//! piecewise-constant controls (values at the interval midpoints)
//! `(t_{q+2} - t_q)/2`, for piecewise-linear ones (values at the nodes)
//! `t_{q+1} - t_q`. The same `.vdm` objective thus means the same in both
//! formulations. Each term `w d^2 / D` (`d` the control difference, `D`
//! the time difference) has exact first and second derivatives:
//! `2wd/D` and `-w d^2 a_j / D^2`, and the Hessian blocks `2w/D`,
//! `-2wd a_j / D^2` and `2w d^2 a_i a_j / D^3`.

use super::spec::ControlInterpolation;
use super::transcribe::Transcription;

/// One pair of consecutive control values and the time between them.
#[derive(Clone, Debug)]
pub(crate) struct RatePair {
    /// Columns of `u_q` and `u_{q+1}`.
    pub c: [usize; 2],
    /// The time difference: columns of the time state and coefficients.
    pub t: [(usize, f64); 2],
    /// Hessian slots: (c0,c0), (c1,c1), (c1,c0).
    pub cc: [usize; 3],
    /// Hessian slots (c_i, t_j), row-major: (c0,t0), (c0,t1), (c1,t0), (c1,t1).
    pub ct: [usize; 4],
    /// Hessian slots: (t0,t0), (t1,t1), (t1,t0).
    pub tt: [usize; 3],
}

/// A rate penalty of one control weighted by time.
#[derive(Clone, Debug)]
pub(crate) struct TimeRate {
    /// Weight.
    pub weight: f64,
    /// Consecutive pairs.
    pub pairs: Vec<RatePair>,
}

/// The pairs of control columns `cols` with their time differences, the
/// time state at mesh node `k` being column `time(k)` (slots left empty).
pub(crate) fn pairs(
    cols: &[usize],
    ci: ControlInterpolation,
    time: impl Fn(usize) -> usize,
) -> Vec<RatePair> {
    (0..cols.len().saturating_sub(1))
        .map(|q| {
            let t = match ci {
                ControlInterpolation::PiecewiseConstant => [(time(q + 2), 0.5), (time(q), -0.5)],
                ControlInterpolation::PiecewiseLinear => [(time(q + 1), 1.0), (time(q), -1.0)],
            };
            RatePair {
                c: [cols[q], cols[q + 1]],
                t,
                cc: [0; 3],
                ct: [0; 4],
                tt: [0; 3],
            }
        })
        .collect()
}

impl RatePair {
    fn parts(&self, x: &[f64]) -> (f64, f64) {
        let d = x[self.c[1]] - x[self.c[0]];
        let dt = self.t[0].1 * x[self.t[0].0] + self.t[1].1 * x[self.t[1].0];
        (d, dt)
    }
}

impl Transcription<'_> {
    /// The time-weighted rate terms' value.
    pub(crate) fn time_rate_value(&self, x: &[f64]) -> f64 {
        let mut f = 0.0;
        for r in &self.time_rates {
            for p in &r.pairs {
                let (d, dt) = p.parts(x);
                f += r.weight * d * d / dt;
            }
        }
        f
    }

    /// Adds the time-weighted rate terms' gradient to `grad`.
    pub(crate) fn time_rate_gradient(&self, x: &[f64], grad: &mut [f64]) {
        for r in &self.time_rates {
            let w = r.weight;
            for p in &r.pairs {
                let (d, dt) = p.parts(x);
                let g = 2.0 * w * d / dt;
                grad[p.c[1]] += g;
                grad[p.c[0]] -= g;
                for &(col, a) in &p.t {
                    grad[col] -= w * d * d * a / (dt * dt);
                }
            }
        }
    }

    /// Adds `sigma` times the time-weighted rate terms' Hessian to `values`.
    pub(crate) fn time_rate_hessian(&self, x: &[f64], sigma: f64, values: &mut [f64]) {
        for r in &self.time_rates {
            let w = sigma * r.weight;
            for p in &r.pairs {
                let (d, dt) = p.parts(x);
                let cc = 2.0 * w / dt;
                values[p.cc[0]] += cc;
                values[p.cc[1]] += cc;
                values[p.cc[2]] -= cc;
                let (a0, a1) = (p.t[0].1, p.t[1].1);
                let ct = -2.0 * w * d / (dt * dt);
                // d/dc0 carries -1, d/dc1 carries +1.
                values[p.ct[0]] -= ct * a0;
                values[p.ct[1]] -= ct * a1;
                values[p.ct[2]] += ct * a0;
                values[p.ct[3]] += ct * a1;
                let tt = 2.0 * w * d * d / (dt * dt * dt);
                values[p.tt[0]] += tt * a0 * a0;
                values[p.tt[1]] += tt * a1 * a1;
                values[p.tt[2]] += tt * a0 * a1;
            }
        }
    }
}
