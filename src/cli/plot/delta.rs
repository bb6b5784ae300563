//! The time difference of two solutions along the track: `t_B(s) - t_A(s)`,
//! B's time interpolated (linearly) onto A's grid of arc lengths, on the
//! stretch both grids cover; and its split into sectors of a fixed length
//! and into the sections where the gap changes trend. Used by `vdm compare`
//! (the tables) and `vdm plot` (the trace).

use vdm_runtime::solution::interpolate;

/// The time difference on A's nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct Delta {
    /// A's arc lengths inside the common stretch, with its ends (m).
    pub s: Vec<f64>,
    /// A's time at those nodes (s).
    pub ta: Vec<f64>,
    /// B's time interpolated at those nodes (s).
    pub tb: Vec<f64>,
    /// `tb - ta` (s): positive where A is ahead.
    pub delta: Vec<f64>,
    /// The stretch each solution covers `(first s, last s)`: A's, B's.
    pub covers: [(f64, f64); 2],
}

/// One row of a split: the stretch `[from, to]` and the times spent on it.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// Start (m).
    pub from: f64,
    /// End (m).
    pub to: f64,
    /// A's time on the stretch (s).
    pub time_a: f64,
    /// B's time on the stretch (s).
    pub time_b: f64,
}

impl Section {
    /// The time B loses on the stretch (s; negative: B gains).
    pub fn gain(&self) -> f64 {
        self.time_b - self.time_a
    }
}

/// Whether `x` never decreases and ends above where it starts.
fn increasing(x: &[f64]) -> bool {
    x.len() >= 2
        && x.iter().all(|v| v.is_finite())
        && x.windows(2).all(|w| w[1] >= w[0])
        && x[x.len() - 1] > x[0]
}

/// `t_B(s) - t_A(s)` on A's nodes of the stretch both cover; an error
/// (as a sentence) when an arc length does not increase along its grid or
/// the two stretches do not overlap.
pub fn delta(sa: &[f64], ta: &[f64], sb: &[f64], tb: &[f64]) -> Result<Delta, String> {
    for (tag, s, t) in [("A", sa, ta), ("B", sb, tb)] {
        if s.len() != t.len() {
            return Err(format!(
                "{tag}'s `s` and `time` have different lengths ({} and {})",
                s.len(),
                t.len()
            ));
        }
        if !increasing(s) {
            return Err(format!(
                "{tag}'s arc length `s` does not increase along its grid"
            ));
        }
        if let Some(k) = t.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "{tag}'s `time` is not finite at node {} of {}",
                k + 1,
                t.len()
            ));
        }
    }
    let covers = [(sa[0], sa[sa.len() - 1]), (sb[0], sb[sb.len() - 1])];
    let lo = covers[0].0.max(covers[1].0);
    let hi = covers[0].1.min(covers[1].1);
    let tol = 1e-9 * (covers[0].1 - covers[0].0).abs().max(1.0);
    let keep: Vec<usize> = (0..sa.len())
        .filter(|&k| sa[k] >= lo - tol && sa[k] <= hi + tol)
        .collect();
    if hi <= lo {
        return Err(format!(
            "the grids do not overlap: A covers s = {:.3} .. {:.3} m, B s = {:.3} .. {:.3} m",
            covers[0].0, covers[0].1, covers[1].0, covers[1].1
        ));
    }
    // A's nodes inside, and the ends of the stretch where A has no node.
    let mut s: Vec<f64> = keep.iter().map(|&k| sa[k]).collect();
    if s[0] > lo + tol {
        s.insert(0, lo);
    }
    if s[s.len() - 1] < hi - tol {
        s.push(hi);
    }
    let ta: Vec<f64> = s.iter().map(|&x| interpolate(sa, ta, x)).collect();
    let tb: Vec<f64> = s.iter().map(|&x| interpolate(sb, tb, x)).collect();
    let delta = tb.iter().zip(&ta).map(|(b, a)| b - a).collect();
    Ok(Delta {
        s,
        ta,
        tb,
        delta,
        covers,
    })
}

impl Delta {
    /// The first and last arc length of the common stretch.
    pub fn stretch(&self) -> (f64, f64) {
        (self.s[0], self.s[self.s.len() - 1])
    }

    /// The difference at the end of the stretch minus that at its start (s).
    pub fn total(&self) -> f64 {
        self.delta[self.delta.len() - 1] - self.delta[0]
    }

    fn section(&self, from: f64, to: f64) -> Section {
        let at = |t: &[f64], x: f64| interpolate(&self.s, t, x);
        Section {
            from,
            to,
            time_a: at(&self.ta, to) - at(&self.ta, from),
            time_b: at(&self.tb, to) - at(&self.tb, from),
        }
    }

    /// The stretch in `n` sectors of equal length, `n` the whole number of
    /// sectors nearest to `length` metres each (at least one).
    pub fn sectors(&self, length: f64) -> Vec<Section> {
        let (lo, hi) = self.stretch();
        let n = ((hi - lo) / length.max(1e-9)).round().max(1.0) as usize;
        let b = |k: usize| {
            if k == n {
                hi
            } else {
                lo + (hi - lo) * k as f64 / n as f64
            }
        };
        (0..n).map(|k| self.section(b(k), b(k + 1))).collect()
    }

    /// The stretch split at the turning points of the difference whose swing
    /// is at least `swing` seconds (smaller wiggles stay inside a section):
    /// each section is one where one solution keeps gaining.
    pub fn trends(&self, swing: f64) -> Vec<Section> {
        let d = &self.delta;
        let mut pivots = vec![0usize];
        // The extreme since the last pivot and the direction from it (0 unknown).
        let (mut ext, mut dir) = (0usize, 0i8);
        for k in 1..d.len() {
            let last = d[*pivots.last().expect("a pivot")];
            match dir {
                0 => {
                    if d[k] - last >= swing {
                        (dir, ext) = (1, k);
                    } else if last - d[k] >= swing {
                        (dir, ext) = (-1, k);
                    }
                }
                1 => {
                    if d[k] >= d[ext] {
                        ext = k;
                    } else if d[ext] - d[k] >= swing {
                        pivots.push(ext);
                        (dir, ext) = (-1, k);
                    }
                }
                _ => {
                    if d[k] <= d[ext] {
                        ext = k;
                    } else if d[k] - d[ext] >= swing {
                        pivots.push(ext);
                        (dir, ext) = (1, k);
                    }
                }
            }
        }
        let end = d.len() - 1;
        if *pivots.last().expect("a pivot") != end {
            pivots.push(end);
        }
        pivots
            .windows(2)
            .map(|w| self.section(self.s[w[0]], self.s[w[1]]))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delta_interpolates_b_onto_a_and_splits_add_up() {
        // A at 10 m/s, B at 10 m/s then 5 m/s after s = 50, on another grid.
        let sa: Vec<f64> = (0..=10).map(|k| 10.0 * k as f64).collect();
        let ta: Vec<f64> = sa.iter().map(|s| s / 10.0).collect();
        let sb: Vec<f64> = (0..=20).map(|k| 5.0 * k as f64).collect();
        let tb: Vec<f64> = sb
            .iter()
            .map(|&s| {
                if s <= 50.0 {
                    s / 10.0
                } else {
                    5.0 + (s - 50.0) / 5.0
                }
            })
            .collect();
        let d = delta(&sa, &ta, &sb, &tb).unwrap();
        assert_eq!(d.s.len(), 11);
        assert!((d.total() - 5.0).abs() < 1e-12);
        let sectors = d.sectors(30.0);
        assert_eq!(sectors.len(), 3);
        let sum: f64 = sectors.iter().map(Section::gain).sum();
        assert!((sum - 5.0).abs() < 1e-12);
        // Level, then rising: one trend (B never gains).
        let trends = d.trends(0.01);
        assert_eq!(trends.len(), 1, "{trends:?}");
        assert!((trends[0].gain() - 5.0).abs() < 1e-12);
    }

    #[test]
    fn grids_that_do_not_overlap_or_decrease_are_refused() {
        let e = delta(&[0.0, 1.0], &[0.0, 1.0], &[2.0, 3.0], &[0.0, 1.0]).unwrap_err();
        assert!(e.contains("do not overlap"), "{e}");
        let e = delta(&[0.0, 1.0], &[0.0, 1.0], &[2.0, 1.0], &[0.0, 1.0]).unwrap_err();
        assert!(e.contains("does not increase"), "{e}");
    }

    #[test]
    fn trends_split_at_swings_above_the_threshold() {
        let s: Vec<f64> = (0..7).map(f64::from).collect();
        let t = s.clone();
        let gaps = [0.0, 0.1, 0.2, 0.1, 0.105, 0.0, 0.3];
        let tb: Vec<f64> = t.iter().zip(gaps).map(|(a, g)| a + g).collect();
        let d = delta(&s, &t, &s, &tb).unwrap();
        let tr = d.trends(0.05);
        let ends: Vec<f64> = tr.iter().map(|x| x.to).collect();
        assert_eq!(ends, vec![2.0, 5.0, 6.0]);
    }
}
