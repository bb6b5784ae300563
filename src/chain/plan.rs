//! The plan of a chain: the steps that a problem's `guess from` and
//! `intervals ... after` ask for, and the refinement steps to a final grid
//! finer than the problem's own.

use vdm_dsl::checked::{Guess, Program};
use vdm_runtime::collocation::Scheme;

use super::REFINE_FACTOR;

/// One solve of the chain: a problem (index into the program) on a grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Step {
    /// The problem.
    pub problem: usize,
    /// Intervals of its grid.
    pub intervals: usize,
    /// The scheme, where it overrides the problem's.
    pub scheme: Option<Scheme>,
}

/// The steps that `guess from` and `intervals ... after` ask for, the
/// requested problem `top` last, on `nodes` intervals (its own where
/// `None`) and `scheme` (its own where `None`). With `from_solution` (the
/// caller starts from a solution of its own, on that many intervals),
/// `top`'s `guess from` is not solved, nor its steps on grids no finer than
/// the solution's: the solution is a start at least as good as theirs.
pub fn plan(
    p: &Program,
    top: usize,
    from_solution: Option<usize>,
    nodes: Option<usize>,
    scheme: Option<Scheme>,
) -> Vec<Step> {
    let mut out = Vec::new();
    plan_into(p, top, from_solution.is_some(), nodes, true, &mut out, 0);
    if let Some(n) = from_solution {
        let last = out.pop();
        out.retain(|s| s.problem != top || s.intervals > n);
        out.extend(last);
    }
    if let Some(last) = out.last_mut() {
        last.scheme = scheme;
    }
    out
}

fn plan_into(
    p: &Program,
    problem: usize,
    from_solution: bool,
    nodes: Option<usize>,
    top: bool,
    out: &mut Vec<Step>,
    depth: usize,
) {
    let pr = &p.problems[problem];
    // The checker refuses cycles of `guess from`; the depth bound is a
    // second guard.
    if let (Guess::From(q), false, true) = (&pr.guess, from_solution && top, depth < 16) {
        if let Some(qi) = p.problems.iter().position(|x| &x.name == q) {
            plan_into(p, qi, false, None, false, out, depth + 1);
        }
    }
    let last = if top {
        nodes.unwrap_or(pr.intervals)
    } else {
        pr.intervals
    };
    // A finer grid than the file's is solved on the file's grid first, then
    // on grids REFINE_FACTOR times finer.
    let mut finer = Vec::new();
    if last > pr.intervals {
        let mut g = pr.intervals;
        while g < last {
            finer.push(g);
            g = g.saturating_mul(REFINE_FACTOR);
        }
    }
    for n in pr.intervals_after.iter().copied().chain(finer) {
        if n < last {
            out.push(Step {
                problem,
                intervals: n,
                scheme: None,
            });
        }
    }
    out.push(Step {
        problem,
        intervals: last,
        scheme: None,
    });
}

#[cfg(test)]
mod tests {
    use super::plan;

    #[test]
    fn a_solution_as_fine_as_a_refinement_step_replaces_it() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/laps.vdm");
        let loaded = crate::load::check(&[file]).unwrap();
        let p = &loaded.program;
        let top = p
            .problems
            .iter()
            .position(|q| q.name == "catalunya_lsd")
            .unwrap();
        let steps = |from: Option<usize>| -> Vec<(String, usize)> {
            plan(p, top, from, None, None)
                .iter()
                .map(|s| (p.problems[s.problem].name.clone(), s.intervals))
                .collect()
        };
        let step = |name: &str, n: usize| (name.to_string(), n);
        // From nothing: the relaxed problem's chain, then 465 and 930.
        let all = steps(None);
        assert_eq!(all.len(), 5, "{all:?}");
        assert_eq!(
            all[3..],
            [step("catalunya_lsd", 465), step("catalunya_lsd", 930)]
        );
        // From a solution: no `guess from`; the 465 step only when the
        // solution is coarser.
        assert_eq!(
            steps(Some(233)),
            [step("catalunya_lsd", 465), step("catalunya_lsd", 930)]
        );
        assert_eq!(steps(Some(465)), [step("catalunya_lsd", 930)]);
        assert_eq!(steps(Some(2000)), [step("catalunya_lsd", 930)]);
    }
}
