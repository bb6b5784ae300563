//! The time grid of a scheme: state nodes, collocation points, control
//! parameters and the scheme's linear relations, all as index/coefficient
//! tables in normalised time `tau = t / T` in `[0, 1]`.
//!
//! Per interval a scheme has local state nodes `0..=inner+1` (0 and `inner+1`
//! are the mesh nodes, shared with the neighbours) and local collocation
//! points. At a point the model sees `x_point = sum c X_node` and the point's
//! own `xdot`, `z`, `u`. A relation row is `sum c X_node - h sum d xdot_point = 0`.
//! This module is pure bookkeeping: no model, no values.

use super::spec::{ControlInterpolation, Scheme};

/// How far inside its interval (a fraction of it) a point on a mesh node
/// samples the inputs that may jump there (see [`Grid::pt_sample`]).
const INSIDE: f64 = 1e-9;

/// One collocation point of an interval (local indices).
struct LocalPoint {
    tau: f64,
    x: Vec<(usize, f64)>,
    weight: f64,
}

/// One relation of an interval: `sum c X - h sum d xdot = 0` (local indices).
#[derive(Clone)]
pub(crate) struct LocalRelation {
    pub x: Vec<(usize, f64)>,
    pub xdot: Vec<(usize, f64)>,
}

/// A scheme's tableau on the unit interval.
struct Tableau {
    inner_tau: Vec<f64>,
    points: Vec<LocalPoint>,
    /// Whether the first point is at tau = 0 and the last at tau = 1, so that
    /// adjacent intervals may share them.
    shared_ends: bool,
    relations: Vec<LocalRelation>,
}

fn tableau(scheme: Scheme) -> Tableau {
    let pt = |tau: f64, x: Vec<(usize, f64)>, weight: f64| LocalPoint { tau, x, weight };
    let rel = |x: Vec<(usize, f64)>, xdot: Vec<(usize, f64)>| LocalRelation { x, xdot };
    match scheme {
        Scheme::Midpoint => Tableau {
            inner_tau: vec![],
            points: vec![pt(0.5, vec![(0, 0.5), (1, 0.5)], 1.0)],
            shared_ends: false,
            relations: vec![rel(vec![(1, 1.0), (0, -1.0)], vec![(0, 1.0)])],
        },
        Scheme::Trapezoidal => Tableau {
            inner_tau: vec![],
            points: vec![pt(0.0, vec![(0, 1.0)], 0.5), pt(1.0, vec![(1, 1.0)], 0.5)],
            shared_ends: true,
            relations: vec![rel(vec![(1, 1.0), (0, -1.0)], vec![(0, 0.5), (1, 0.5)])],
        },
        Scheme::HermiteSimpson => Tableau {
            inner_tau: vec![0.5],
            points: vec![
                pt(0.0, vec![(0, 1.0)], 1.0 / 6.0),
                pt(0.5, vec![(1, 1.0)], 4.0 / 6.0),
                pt(1.0, vec![(2, 1.0)], 1.0 / 6.0),
            ],
            shared_ends: true,
            relations: vec![
                rel(
                    vec![(1, 1.0), (0, -0.5), (2, -0.5)],
                    vec![(0, 0.125), (2, -0.125)],
                ),
                rel(
                    vec![(2, 1.0), (0, -1.0)],
                    vec![(0, 1.0 / 6.0), (1, 4.0 / 6.0), (2, 1.0 / 6.0)],
                ),
            ],
        },
        Scheme::Radau3 => {
            let r6 = 6f64.sqrt();
            let c = [(4.0 - r6) / 10.0, (4.0 + r6) / 10.0, 1.0];
            let a = [
                [
                    (88.0 - 7.0 * r6) / 360.0,
                    (296.0 - 169.0 * r6) / 1800.0,
                    (-2.0 + 3.0 * r6) / 225.0,
                ],
                [
                    (296.0 + 169.0 * r6) / 1800.0,
                    (88.0 + 7.0 * r6) / 360.0,
                    (-2.0 - 3.0 * r6) / 225.0,
                ],
                [(16.0 - r6) / 36.0, (16.0 + r6) / 36.0, 1.0 / 9.0],
            ];
            Tableau {
                inner_tau: vec![c[0], c[1]],
                points: (0..3)
                    .map(|i| pt(c[i], vec![(i + 1, 1.0)], a[2][i]))
                    .collect(),
                shared_ends: false,
                relations: (0..3)
                    .map(|i| {
                        rel(
                            vec![(i + 1, 1.0), (0, -1.0)],
                            (0..3).map(|j| (j, a[i][j])).collect(),
                        )
                    })
                    .collect(),
            }
        }
    }
}

/// The global grid of a problem with `n` intervals.
#[derive(Clone)]
pub(crate) struct Grid {
    /// Number of intervals.
    pub n: usize,
    /// Normalised time of every state node.
    pub sn_tau: Vec<f64>,
    /// State node of each mesh node `k = 0..=n`.
    pub mesh_sn: Vec<usize>,
    /// Normalised time of every point.
    pub pt_tau: Vec<f64>,
    /// Where a point samples the inputs that may jump at a mesh node (the
    /// track's curvature at a segment's end, a held control's step): its
    /// own time, but for a point on a mesh node that only its interval has
    /// (piecewise-constant controls) a hair inside that interval, so that
    /// each side of the node sees its own one-sided value.
    pub pt_sample: Vec<f64>,
    /// State combination of every point: `(state node, coefficient)`.
    pub pt_x: Vec<Vec<(usize, f64)>>,
    /// Quadrature weight of every point, in units of `h` (summed over the intervals sharing it).
    pub pt_weight: Vec<f64>,
    /// Control combination of every point: `(control parameter, coefficient)`.
    pub pt_u: Vec<Vec<(usize, f64)>>,
    /// Normalised time that each control parameter represents.
    pub cp_tau: Vec<f64>,
    /// Distance between consecutive control parameters, in units of `h`
    /// (all 1 on an equal mesh).
    pub cp_gap: Vec<f64>,
    /// Relations of every interval, in global indices (state nodes, points).
    pub relations: Vec<LocalRelation>,
    /// Stage of every state node, point and control parameter for the KKT
    /// ordering: its interval, or for what sits on a mesh node (shared by
    /// two intervals) the interval that ends there (the first interval for
    /// the initial node).
    pub stages: GridStages,
}

/// Stages of the grid's unknowns (see [`Grid::stages`]).
#[derive(Clone)]
pub(crate) struct GridStages {
    /// Stage of every state node.
    pub sn: Vec<u32>,
    /// Stage of every point.
    pub pt: Vec<u32>,
    /// Stage of every control parameter.
    pub cp: Vec<u32>,
}

impl Grid {
    /// Whether its mesh nodes are `mesh` (normalised positions; `None`:
    /// equal intervals), to 1e-9 (positions read back from a result's arc
    /// lengths differ from the grid's in the last bits; two rules' meshes
    /// by far more): a mesh along a track of as many intervals by another
    /// rule is another grid.
    pub fn has_mesh(&self, mesh: Option<&[f64]>) -> bool {
        let nf = self.n as f64;
        self.mesh_sn.len() == mesh.map_or(self.n + 1, |m| m.len())
            && self.mesh_sn.iter().enumerate().all(|(k, &i)| {
                let want = mesh.map_or(k as f64 / nf, |m| m[k]);
                (self.sn_tau[i] - want).abs() <= 1e-9
            })
    }

    /// The grid of `scheme` on `n >= 1` equal intervals with controls interpolated by `ci`.
    pub fn new(scheme: Scheme, n: usize, ci: ControlInterpolation) -> Grid {
        Grid::build(scheme, n, None, ci)
    }

    /// The grid of `scheme` on the mesh `mesh` (normalised node positions,
    /// `0 = mesh[0] < mesh[1] < ... < mesh[n] = 1`, `n >= 1`). Interval `k`
    /// has the length `f_k h` with `h = T/n` and `f_k = n (mesh[k+1] -
    /// mesh[k])`: the relations' `xdot` coefficients and the quadrature
    /// weights carry `f_k`, so that every use of `h` stays `T/n`.
    pub fn with_mesh(scheme: Scheme, mesh: &[f64], ci: ControlInterpolation) -> Grid {
        Grid::build(scheme, mesh.len().saturating_sub(1).max(1), Some(mesh), ci)
    }

    fn build(scheme: Scheme, n: usize, mesh: Option<&[f64]>, ci: ControlInterpolation) -> Grid {
        let tab = tableau(scheme);
        let inner = tab.inner_tau.len();
        let nf = n as f64;
        let ends = |k: usize| mesh.and_then(|m| Some((*m.get(k)?, *m.get(k + 1)?)));
        let at = |k: usize, t: f64| -> f64 {
            match ends(k) {
                Some((a, b)) => a + t * (b - a),
                None => (k as f64 + t) / nf,
            }
        };
        let factor = |k: usize| -> f64 {
            match ends(k) {
                Some((a, b)) => nf * (b - a),
                None => 1.0,
            }
        };
        let mut sn_tau = Vec::with_capacity(n * (inner + 1) + 1);
        let mut mesh_sn = Vec::with_capacity(n + 1);
        for k in 0..n {
            mesh_sn.push(sn_tau.len());
            sn_tau.push(at(k, 0.0));
            for t in &tab.inner_tau {
                sn_tau.push(at(k, *t));
            }
        }
        mesh_sn.push(sn_tau.len());
        sn_tau.push(1.0);
        // Node points are shared only with continuous controls; with piecewise
        // constant controls each side of a node has its own xdot, z and u.
        let shared = tab.shared_ends && ci == ControlInterpolation::PiecewiseLinear;
        let npl = tab.points.len();
        let stride = if shared { npl - 1 } else { npl };
        let n_pt = if shared { n * stride + 1 } else { n * stride };
        let mut pt_tau = vec![0.0; n_pt];
        let mut pt_sample = vec![0.0; n_pt];
        let mut pt_x = vec![Vec::new(); n_pt];
        let mut pt_weight = vec![0.0; n_pt];
        let mut pt_u = vec![Vec::new(); n_pt];
        let mut pt_stage = vec![0u32; n_pt];
        let ending = |k: usize| k.saturating_sub(1) as u32;
        let mut relations = Vec::with_capacity(n * tab.relations.len());
        for k in 0..n {
            let sn0 = k * (inner + 1);
            for (j, p) in tab.points.iter().enumerate() {
                let g = k * stride + j;
                let owner = !shared || j + 1 < npl || k + 1 == n;
                pt_weight[g] += p.weight * factor(k);
                if !owner {
                    continue;
                }
                pt_tau[g] = at(k, p.tau);
                pt_sample[g] = if shared {
                    pt_tau[g]
                } else {
                    at(k, p.tau.clamp(INSIDE, 1.0 - INSIDE))
                };
                pt_stage[g] = if shared && j == 0 {
                    ending(k)
                } else {
                    k as u32
                };
                pt_x[g] = p.x.iter().map(|&(i, c)| (sn0 + i, c)).collect();
                pt_u[g] = match ci {
                    ControlInterpolation::PiecewiseConstant => vec![(k, 1.0)],
                    ControlInterpolation::PiecewiseLinear if p.tau == 0.0 => vec![(k, 1.0)],
                    ControlInterpolation::PiecewiseLinear if p.tau == 1.0 => vec![(k + 1, 1.0)],
                    ControlInterpolation::PiecewiseLinear => vec![(k, 1.0 - p.tau), (k + 1, p.tau)],
                };
            }
            for r in &tab.relations {
                relations.push(LocalRelation {
                    x: r.x.iter().map(|&(i, c)| (sn0 + i, c)).collect(),
                    xdot: r
                        .xdot
                        .iter()
                        .map(|&(j, d)| (k * stride + j, d * factor(k)))
                        .collect(),
                });
            }
        }
        let cp_tau: Vec<f64> = match ci {
            ControlInterpolation::PiecewiseConstant => (0..n).map(|k| at(k, 0.5)).collect(),
            ControlInterpolation::PiecewiseLinear => (0..=n)
                .map(|k| {
                    mesh.and_then(|m| m.get(k).copied())
                        .unwrap_or(k as f64 / nf)
                })
                .collect(),
        };
        let mut sn_stage: Vec<u32> = (0..n)
            .flat_map(|k| std::iter::once(ending(k)).chain(std::iter::repeat_n(k as u32, inner)))
            .collect();
        sn_stage.push(ending(n));
        let cp_stage = match ci {
            ControlInterpolation::PiecewiseConstant => (0..n as u32).collect(),
            ControlInterpolation::PiecewiseLinear => (0..=n).map(ending).collect(),
        };
        let cp_gap = match mesh {
            Some(_) => cp_tau.windows(2).map(|w| nf * (w[1] - w[0])).collect(),
            None => vec![1.0; cp_tau.len().saturating_sub(1)],
        };
        Grid {
            n,
            cp_gap,
            sn_tau,
            mesh_sn,
            pt_tau,
            pt_sample,
            pt_x,
            pt_weight,
            pt_u,
            cp_tau,
            relations,
            stages: GridStages {
                sn: sn_stage,
                pt: pt_stage,
                cp: cp_stage,
            },
        }
    }

    /// The normalised time of relation `r`: the mean of its state nodes'.
    pub fn relation_tau(&self, r: usize) -> f64 {
        let x = &self.relations[r].x;
        x.iter().map(|&(sn, _)| self.sn_tau[sn]).sum::<f64>() / x.len().max(1) as f64
    }

    /// Number of state nodes.
    pub fn n_sn(&self) -> usize {
        self.sn_tau.len()
    }

    /// Number of collocation points.
    pub fn n_pt(&self) -> usize {
        self.pt_tau.len()
    }

    /// Number of control parameters (per free control).
    pub fn n_cp(&self) -> usize {
        self.cp_tau.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_on_a_node_sample_inside_their_own_interval() {
        let n = 4;
        for scheme in [Scheme::Trapezoidal, Scheme::HermiteSimpson, Scheme::Radau3] {
            let g = Grid::new(scheme, n, ControlInterpolation::PiecewiseConstant);
            for (p, (&t, &at)) in g.pt_tau.iter().zip(&g.pt_sample).enumerate() {
                let k = g.stages.pt[p] as f64;
                let (a, b) = (k / n as f64, (k + 1.0) / n as f64);
                // Inside the point's own interval, and at its own time
                // unless that is a node.
                assert!(at > a && at < b, "{scheme:?} point {p}: {at} in ({a}, {b})");
                let on_node = (t - a).abs() < 1e-15 || (t - b).abs() < 1e-15;
                assert!(on_node || at == t, "{scheme:?} point {p}");
                assert!((at - t).abs() < 1e-9, "{scheme:?} point {p}");
            }
        }
        // Node points shared by two intervals (continuous controls) sample
        // at the node.
        for scheme in [Scheme::Trapezoidal, Scheme::HermiteSimpson] {
            let g = Grid::new(scheme, n, ControlInterpolation::PiecewiseLinear);
            assert_eq!(g.pt_sample, g.pt_tau, "{scheme:?}");
        }
    }

    #[test]
    fn quadrature_weights_sum_to_n_and_points_are_ordered() {
        for s in Scheme::ALL {
            for ci in [
                ControlInterpolation::PiecewiseConstant,
                ControlInterpolation::PiecewiseLinear,
            ] {
                let g = Grid::new(s, 5, ci);
                let w: f64 = g.pt_weight.iter().sum();
                assert!((w - 5.0).abs() < 1e-12, "{s:?}");
                assert!(g.pt_tau.windows(2).all(|t| t[0] <= t[1]), "{s:?}");
                assert!(g.sn_tau.windows(2).all(|t| t[0] < t[1]), "{s:?}");
                assert_eq!(g.mesh_sn.len(), 6);
                assert!(g.pt_u.iter().all(|u| u.iter().all(|&(c, _)| c < g.n_cp())));
                assert_eq!(g.relations.len() % 5, 0);
            }
        }
    }

    #[test]
    fn relations_integrate_polynomials_exactly() {
        // x = t^3 on [0, 1] with one interval, xdot = 3 t^2: relations of the
        // order-4 and order-5 schemes hold exactly (h = 1).
        for s in [Scheme::HermiteSimpson, Scheme::Radau3] {
            let g = Grid::new(s, 1, ControlInterpolation::PiecewiseConstant);
            for r in &g.relations {
                let lhs: f64 =
                    r.x.iter()
                        .map(|&(i, c)| c * g.sn_tau[i].powi(3))
                        .sum::<f64>()
                        - r.xdot
                            .iter()
                            .map(|&(j, d)| d * 3.0 * g.pt_tau[j].powi(2))
                            .sum::<f64>();
                assert!(lhs.abs() < 1e-14, "{s:?}: {lhs}");
            }
        }
    }
}
