//! The iteration log in IPOPT's columns and the final summary, written to
//! the caller's sink.

use std::io::Write;

use super::formulation::Nlp;
use super::ipm::{Errors, Ipm};
use super::status::{Solution, Status};

/// Formats like C's `%.{prec}e` (exponent with sign and two digits).
pub(crate) fn sci(v: f64, prec: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let s = format!("{v:.prec$e}");
    match s.split_once('e') {
        Some((mant, exp)) => {
            let (sign, digits) = match exp.strip_prefix('-') {
                Some(d) => ('-', d),
                None => ('+', exp),
            };
            format!("{mant}e{sign}{digits:0>2}")
        }
        None => s,
    }
}

/// The column header of the iteration log (vdm's and the IPOPT bridge's).
pub(super) const HEADER: &str =
    "iter    objective    inf_pr   inf_du lg(mu)  ||d||  lg(rg) alpha_du alpha_pr  ls";

impl<N: Nlp> Ipm<'_, N> {
    /// Writes the line of the current iterate (and the header every 10 lines).
    pub(super) fn log_iteration(&mut self, e: &Errors) {
        if self.settings.print_level < super::settings::PrintLevel::Iterations {
            return;
        }
        let iter = self.iterations();
        let obj = self.nlp.unscaled_objective(self.iterate.f);
        let reg = if self.info.reg > 0.0 {
            format!("{:5.1}", self.info.reg.log10())
        } else {
            "    -".to_string()
        };
        let line = format!(
            "{:4}{} {} {} {} {:5.1} {} {} {} {}{} {:3}",
            iter,
            if self.is_resto { 'r' } else { ' ' },
            sci(obj, 7),
            sci(e.unscaled.0, 2),
            sci(e.dual, 2),
            self.barrier.mu.log10(),
            sci(self.info.dnorm, 2),
            reg,
            sci(self.info.alpha_du, 2),
            sci(self.info.alpha_pr, 2),
            self.info.tag,
            self.info.ls,
        );
        let header = iter % 10 == 0;
        if let Some(out) = self.log.as_mut() {
            if header {
                let _ = writeln!(out, "{HEADER}");
            }
            let _ = writeln!(out, "{line}");
        }
    }
}

/// Writes the final summary of a solve.
pub(crate) fn write_summary(out: &mut dyn Write, sol: &Solution) {
    let t = &sol.timings;
    let secs = |d: std::time::Duration| d.as_secs_f64();
    let _ = writeln!(out);
    let _ = writeln!(out, "Number of iterations............: {}", sol.iterations);
    let _ = writeln!(
        out,
        "Objective.......................: {}",
        sci(sol.objective, 16)
    );
    let _ = writeln!(
        out,
        "Constraint violation............: {}",
        sci(sol.constraint_violation, 16)
    );
    let _ = writeln!(
        out,
        "Dual infeasibility..............: {}",
        sci(sol.dual_infeasibility, 16)
    );
    let _ = writeln!(
        out,
        "Complementarity.................: {}",
        sci(sol.complementarity, 16)
    );
    let _ = writeln!(
        out,
        "Overall NLP error (scaled)......: {}",
        sci(sol.optimality_error, 16)
    );
    let _ = writeln!(
        out,
        "Objective / constraint evals....: {} / {}",
        sol.objective_evaluations, sol.constraint_evaluations
    );
    let _ = writeln!(
        out,
        "Total wall time (s).............: {:.4}",
        secs(t.total)
    );
    let _ = writeln!(
        out,
        "  function evaluations..........: {:.4}",
        secs(t.function_evaluations)
    );
    let _ = writeln!(
        out,
        "  KKT assembly..................: {:.4}",
        secs(t.kkt_assembly)
    );
    let _ = writeln!(
        out,
        "  KKT analysis..................: {:.4}",
        secs(t.analysis)
    );
    let _ = writeln!(
        out,
        "  factorization.................: {:.4}",
        secs(t.factorization)
    );
    let _ = writeln!(
        out,
        "  solves........................: {:.4}",
        secs(t.solves)
    );
    let _ = writeln!(
        out,
        "  other.........................: {:.4}",
        secs(t.other)
    );
    if t.factorizations > 0 {
        let _ = writeln!(
            out,
            "KKT factorizations / solves (inaccurate) / refinement products: {} / {} ({}) / {}",
            t.factorizations, t.kkt_solves, t.inaccurate_solves, t.refinement_products
        );
    }
    if let Some(why) = why_so_many(sol) {
        let _ = writeln!(out, "{why}");
    }
    let _ = writeln!(out, "EXIT: {:?}", sol.status);
    if matches!(
        sol.status,
        Status::MaxIterations | Status::MaxTime | Status::Stalled
    ) && sol.objective < -UNBOUNDED_OBJECTIVE
    {
        let _ = writeln!(
            out,
            "The objective fell to {:.3e}: nothing may bound what it asks for (an unbounded \
             problem: a control or state without the bound that would hold it). The iterates \
             stayed below diverging_iterates_tol, which would have ended the solve `diverging`.",
            sol.objective
        );
    }
    if sol.status == Status::Infeasible {
        let _ = writeln!(
            out,
            "The iterate converged to a point of local infeasibility: a minimum of the constraint \
             violation that is not zero. The problem may still be feasible elsewhere; another guess \
             (a coarser grid's solution, a better final time: `time in [lo, hi]`) may find it."
        );
    }
}

/// A minimised objective below minus this at a solve that did not converge
/// is reported as a sign of an unbounded problem.
const UNBOUNDED_OBJECTIVE: f64 = 1e12;

/// From this many iterations on, the summary says what they had to do.
pub(crate) const MANY_ITERATIONS: usize = 100;

/// Why a solve took [`MANY_ITERATIONS`] or more: what its iterations had
/// to do besides full Newton steps, with what usually helps. `None` for a
/// shorter solve, or when nothing was out of the ordinary.
pub(crate) fn why_so_many(sol: &Solution) -> Option<String> {
    let p = &sol.profile;
    let t = &sol.timings;
    if sol.iterations < MANY_ITERATIONS {
        return None;
    }
    let mut parts = Vec::new();
    if p.cut_steps > 0 {
        parts.push(format!(
            "{} cut the step four times or more in the line search (the start is far from \
             where the constraints hold: a guess from a coarser grid or an easier problem \
             usually helps)",
            p.cut_steps
        ));
    }
    if p.regularised > 0 {
        parts.push(format!(
            "{} needed a Hessian regularisation (negative curvature: the problem is not \
             convex there)",
            p.regularised
        ));
    }
    if p.restorations > 0 {
        parts.push(format!(
            "{} feasibility restoration phase{} (the steps could not reduce the violation)",
            p.restorations,
            if p.restorations == 1 { "" } else { "s" }
        ));
    }
    if t.inaccurate_solves > 0 {
        parts.push(format!(
            "{} of {} KKT solves stayed inaccurate after refinement (an ill-conditioned \
             KKT matrix)",
            t.inaccurate_solves, t.kkt_solves
        ));
    }
    (!parts.is_empty()).then(|| format!("Why {} iterations: {}.", sol.iterations, parts.join("; ")))
}

#[cfg(test)]
mod tests {
    use super::sci;

    #[test]
    fn a_long_solve_says_what_its_iterations_had_to_do() {
        use super::super::status::{IterationProfile, Solution, Status, Timings};
        let mut sol = Solution {
            status: Status::Solved,
            x: vec![],
            lambda: vec![],
            z_lower: vec![],
            z_upper: vec![],
            g: vec![],
            objective: 0.0,
            constraint_violation: 0.0,
            dual_infeasibility: 0.0,
            complementarity: 0.0,
            optimality_error: 0.0,
            iterations: 365,
            mu: 0.0,
            objective_evaluations: 0,
            constraint_evaluations: 0,
            timings: Timings {
                kkt_solves: 400,
                inaccurate_solves: 12,
                ..Timings::default()
            },
            profile: IterationProfile {
                cut_steps: 120,
                regularised: 51,
                restorations: 1,
            },
        };
        let why = super::why_so_many(&sol).unwrap();
        assert!(
            why.starts_with("Why 365 iterations: 120 cut the step"),
            "{why}"
        );
        assert!(
            why.contains("; 51 needed a Hessian regularisation"),
            "{why}"
        );
        assert!(
            why.contains("; 1 feasibility restoration phase (the"),
            "{why}"
        );
        assert!(
            why.contains("; 12 of 400 KKT solves stayed inaccurate"),
            "{why}"
        );
        sol.iterations = 99;
        assert_eq!(super::why_so_many(&sol), None);
        sol.iterations = 365;
        sol.profile = IterationProfile::default();
        sol.timings = Timings::default();
        assert_eq!(super::why_so_many(&sol), None);
    }

    #[test]
    fn scientific_format_matches_c() {
        assert_eq!(sci(16.109693, 7), "1.6109693e+01");
        assert_eq!(sci(0.00012, 2), "1.20e-04");
        assert_eq!(sci(0.0, 2), "0.00e+00");
        assert_eq!(sci(-2.5e-120, 2), "-2.50e-120");
    }
}
