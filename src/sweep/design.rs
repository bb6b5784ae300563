//! The points of a study, in neighbour order: a grid of every combination
//! in serpentine order (consecutive points differ by one step of one
//! parameter), a list or a Latin hypercube along a nearest-neighbour path.
//! Deterministic: the same study gives the same points in the same order on
//! every machine (the hypercube's generator is SplitMix64, defined here).

use super::study::Swept;

/// How a study forms its points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Design {
    /// Every combination of the parameters' values.
    Grid,
    /// Point i takes the i-th value of every parameter.
    List,
    /// `points` points of a Latin hypercube over the parameters' ranges,
    /// drawn from `seed`.
    LatinHypercube {
        /// The number of points.
        points: usize,
        /// The seed.
        seed: u64,
    },
}

/// The points of `design` over `params` (each point one value per
/// parameter), in neighbour order.
pub fn points(design: Design, params: &[Swept]) -> Vec<Vec<f64>> {
    match design {
        Design::Grid => grid(params),
        Design::List => {
            let n = params.first().map_or(0, |p| p.values.len());
            let pts: Vec<Vec<f64>> = (0..n)
                .map(|i| params.iter().map(|p| p.values[i]).collect())
                .collect();
            nearest_path(pts, params, 0)
        }
        Design::LatinHypercube { points, seed } => {
            let pts = latin_hypercube(params, points, seed);
            // Start at the corner of the lowest values.
            let start = (0..pts.len())
                .min_by(|&a, &b| {
                    let s = |i: usize| normalised(&pts[i], params).iter().sum::<f64>();
                    s(a).total_cmp(&s(b))
                })
                .unwrap_or(0);
            nearest_path(pts, params, start)
        }
    }
}

/// The number of points of `design` over `params`, `None` past `usize`.
pub fn count(design: Design, params: &[Swept]) -> Option<usize> {
    match design {
        Design::Grid => params
            .iter()
            .try_fold(1usize, |acc, p| acc.checked_mul(p.values.len())),
        Design::List => Some(params.first().map_or(0, |p| p.values.len())),
        Design::LatinHypercube { points, .. } => Some(points),
    }
}

/// Every combination, the last parameter fastest, each run of it reversed
/// on every other pass (boustrophedon), so that consecutive points differ in
/// one parameter by one step.
fn grid(params: &[Swept]) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = vec![Vec::new()];
    for p in params {
        let mut next = Vec::with_capacity(out.len() * p.values.len());
        for (k, prefix) in out.iter().enumerate() {
            let forward = k % 2 == 0;
            for j in 0..p.values.len() {
                let v = p.values[if forward { j } else { p.values.len() - 1 - j }];
                let mut q = prefix.clone();
                q.push(v);
                next.push(q);
            }
        }
        out = next;
    }
    out
}

/// Coordinates scaled to [0, 1] by each parameter's range of values (a
/// parameter of one value is 0).
fn normalised(point: &[f64], params: &[Swept]) -> Vec<f64> {
    point
        .iter()
        .zip(params)
        .map(|(&v, p)| {
            let lo = p.values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = p.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if hi > lo {
                (v - lo) / (hi - lo)
            } else {
                0.0
            }
        })
        .collect()
}

/// The squared distance of two points in normalised coordinates.
pub fn distance2(a: &[f64], b: &[f64], params: &[Swept]) -> f64 {
    normalised(a, params)
        .iter()
        .zip(normalised(b, params))
        .map(|(x, y)| (x - y) * (x - y))
        .sum()
}

/// The points reordered along a greedy nearest-neighbour path from
/// `start` (ties to the lower original index).
fn nearest_path(pts: Vec<Vec<f64>>, params: &[Swept], start: usize) -> Vec<Vec<f64>> {
    if pts.is_empty() {
        return pts;
    }
    let norm: Vec<Vec<f64>> = pts.iter().map(|p| normalised(p, params)).collect();
    let mut left: Vec<usize> = (0..pts.len()).filter(|&i| i != start).collect();
    let mut order = vec![start];
    let mut at = start;
    while !left.is_empty() {
        let (pos, _) = left
            .iter()
            .enumerate()
            .map(|(pos, &i)| {
                let d: f64 = norm[at]
                    .iter()
                    .zip(&norm[i])
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum();
                (pos, d)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("points are left");
        at = left.remove(pos);
        order.push(at);
    }
    order.into_iter().map(|i| pts[i].clone()).collect()
}

/// SplitMix64 (Steele, Lea, Flood 2014): a small generator whose sequence
/// for a seed is fixed forever.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in 0..n.
    fn below(&mut self, n: usize) -> usize {
        (self.unit() * n as f64) as usize % n.max(1)
    }
}

/// `k` points, one in each of the k strata of every parameter's range,
/// the strata of each parameter in a random permutation and each point
/// uniform inside its stratum (McKay, Beckman, Conover 1979).
fn latin_hypercube(params: &[Swept], k: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix(seed);
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(params.len());
    for p in params {
        let (lo, hi) = (p.values[0], p.values[1]);
        let mut strata: Vec<usize> = (0..k).collect();
        for i in (1..k).rev() {
            let j = rng.below(i + 1);
            strata.swap(i, j);
        }
        columns.push(
            strata
                .iter()
                .map(|&s| lo + (hi - lo) * (s as f64 + rng.unit()) / k as f64)
                .collect(),
        );
    }
    (0..k)
        .map(|i| columns.iter().map(|c| c[i]).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn swept(values: &[f64]) -> Swept {
        Swept {
            key: "k".into(),
            unit: "1".into(),
            values: values.to_vec(),
        }
    }

    #[test]
    fn a_grid_is_every_combination_each_one_step_from_the_last() {
        let params = [swept(&[1.0, 2.0, 3.0]), swept(&[10.0, 20.0])];
        let pts = points(Design::Grid, &params);
        assert_eq!(
            pts,
            vec![
                vec![1.0, 10.0],
                vec![1.0, 20.0],
                vec![2.0, 20.0],
                vec![2.0, 10.0],
                vec![3.0, 10.0],
                vec![3.0, 20.0],
            ]
        );
    }

    #[test]
    fn a_latin_hypercube_has_one_point_per_stratum_and_is_reproducible() {
        let params = [swept(&[0.0, 1.0]), swept(&[5.0, 6.0])];
        let a = points(
            Design::LatinHypercube {
                points: 16,
                seed: 3,
            },
            &params,
        );
        let b = points(
            Design::LatinHypercube {
                points: 16,
                seed: 3,
            },
            &params,
        );
        let c = points(
            Design::LatinHypercube {
                points: 16,
                seed: 4,
            },
            &params,
        );
        assert_eq!(a, b);
        assert_ne!(a, c);
        for (d, lo) in [(0, 0.0), (1, 5.0)] {
            let mut strata: Vec<usize> = a.iter().map(|p| ((p[d] - lo) * 16.0) as usize).collect();
            strata.sort();
            assert_eq!(strata, (0..16).collect::<Vec<_>>());
        }
    }

    #[test]
    fn a_list_keeps_its_points_and_starts_at_the_first() {
        let params = [swept(&[0.0, 9.0, 1.0, 8.0])];
        let pts = points(Design::List, &params);
        assert_eq!(pts, vec![vec![0.0], vec![1.0], vec![8.0], vec![9.0]]);
    }
}
