//! Where a model cannot be evaluated: the first collocation point, and the
//! first row there, whose value or derivative is not finite (or whose
//! evaluation fails) at a point of the transcription. The message of an
//! `evaluation_error` is built from it; the caller maps the row's name to its
//! source line. This module reads the model and the transcription, and
//! changes nothing.

use crate::model::EvalError;

use super::transcribe::Transcription;

/// What was not finite at an [`EvaluationSite`].
#[derive(Clone, Debug, PartialEq)]
pub enum SiteKind {
    /// The row's value (NaN or infinite).
    Value(f64),
    /// A first derivative of the row, with respect to the named entry.
    Derivative(String),
    /// Second derivatives at this point (the row is not known: the Hessian
    /// is a sum over the rows).
    SecondDerivative,
    /// The model refused the point (an [`EvalError`]).
    Refused(String),
}

/// The first place where the model cannot be evaluated at a point of the
/// transcription.
#[derive(Clone, Debug, PartialEq)]
pub struct EvaluationSite {
    /// The collocation point (0-based, in time order).
    pub point: usize,
    /// Its position along the horizon: time in the time domain, arc length
    /// in the spatial formulation (the independent variable's value).
    pub at: f64,
    /// The row (equation, constraint or objective term) by its model name;
    /// `None` when the failure is not of one row.
    pub row: Option<String>,
    /// What was not finite.
    pub kind: SiteKind,
    /// The model point there: every entry of `v` by name, with its value.
    pub values: Vec<(String, f64)>,
    /// The parameters by key (`group.name`), with their values.
    pub params: Vec<(String, f64)>,
}

impl EvaluationSite {
    /// What failed, without the point (see the `Display` form for both).
    pub fn what(&self) -> String {
        match (&self.row, &self.kind) {
            (Some(r), SiteKind::Value(v)) => format!("`{r}` evaluates to {v}"),
            (Some(r), SiteKind::Derivative(x)) => {
                format!("the derivative of `{r}` with respect to `{x}` is not finite")
            }
            (_, SiteKind::SecondDerivative) => "second derivatives are not finite".into(),
            (_, SiteKind::Refused(e)) => format!("the model cannot be evaluated ({e})"),
            (None, _) => "the model is not finite".into(),
        }
    }
}

impl std::fmt::Display for EvaluationSite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} at collocation point {} ({:.6})",
            self.what(),
            self.point,
            self.at
        )
    }
}

impl Transcription<'_> {
    /// The first collocation point where the model's rows, first or second
    /// derivatives at the point of `x` (NLP variables, as the solver's
    /// iterate) are not finite; `None` when everything is finite there
    /// (the failure was elsewhere, e.g. in a track or boundary row).
    pub fn evaluation_site(&self, x: &[f64]) -> Option<EvaluationSite> {
        if x.len() != self.layout.n {
            return None;
        }
        let info = self.model.info();
        let n_v = self.layout.n_v;
        let mut v = vec![0.0; n_v];
        let mut rows = vec![0.0; info.n_rows()];
        let jac_pat = self.model.jacobian_pattern();
        let mut jac = vec![0.0; jac_pat.len()];
        let mut hess = vec![0.0; self.model.hessian_pattern().len()];
        let ones = vec![1.0; info.n_rows()];
        let horizon = self.final_time_at(x);
        for p in 0..self.layout.n_pt {
            self.point_v(p, x, &mut v);
            let refused = |e: EvalError| SiteKind::Refused(e.to_string());
            let found = match self.model.residual(&v, &self.params, &mut rows) {
                Err(e) => Some((None, refused(e))),
                Ok(()) => rows
                    .iter()
                    .position(|r| !r.is_finite())
                    .map(|i| (Some(i), SiteKind::Value(rows[i]))),
            };
            let found = found.or_else(|| match self.model.jacobian(&v, &self.params, &mut jac) {
                Err(e) => Some((None, refused(e))),
                Ok(()) => jac.iter().position(|d| !d.is_finite()).map(|k| {
                    let (r, c) = jac_pat[k];
                    let var = info.vars[c as usize].name.to_string();
                    (Some(r as usize), SiteKind::Derivative(var))
                }),
            });
            let found =
                found.or_else(
                    || match self.model.hessian(&v, &self.params, &ones, &mut hess) {
                        Err(e) => Some((None, refused(e))),
                        Ok(()) => (!hess.iter().all(|h| h.is_finite()))
                            .then_some((None, SiteKind::SecondDerivative)),
                    },
                );
            if let Some((row, kind)) = found {
                return Some(EvaluationSite {
                    point: p,
                    at: self.grid.pt_tau[p] * horizon,
                    row: row.map(|i| info.rows[i].name.to_string()),
                    kind,
                    values: (info.vars.iter().zip(&v))
                        .map(|(var, &x)| (var.name.to_string(), x))
                        .collect(),
                    params: (info.params.iter().zip(&self.params))
                        .map(|(p, &x)| (p.key.to_string(), x))
                        .collect(),
                });
            }
        }
        None
    }
}
