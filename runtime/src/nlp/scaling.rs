//! Problem scaling: the user's scale factors combined with IPOPT's
//! gradient-based scaling (`nlp_scaling_max_gradient`), computed once at the
//! starting point.

use super::settings::Settings;

/// Scale factors: the solver works with `dx * x`, `df * f` and `dg * g`.
#[derive(Debug, Clone)]
pub(crate) struct Scaling {
    /// Variable factors.
    pub dx: Vec<f64>,
    /// Constraint factors.
    pub dg: Vec<f64>,
    /// Objective factor.
    pub df: f64,
}

/// Multiplies the objective and constraint factors by IPOPT's gradient-based
/// factors `min(1, max_gradient / ||gradient||_inf)` (at least
/// `nlp_scaling_min_value`). `grad` is the objective gradient and `jac`
/// (rows, cols, values) the Jacobian at the starting point, both in user
/// units; `None` when they could not be evaluated (factors left unchanged).
pub(crate) fn gradient_scaling(
    scaling: &mut Scaling,
    settings: &Settings,
    grad: Option<&[f64]>,
    jac: Option<(&[usize], &[usize], &[f64])>,
) {
    let factor = |norm: f64| {
        if norm > settings.nlp_scaling_max_gradient {
            (settings.nlp_scaling_max_gradient / norm).max(settings.nlp_scaling_min_value)
        } else {
            1.0
        }
    };
    if let Some(g) = grad {
        let norm = g.iter().enumerate().fold(0.0f64, |a, (j, v)| {
            a.max((scaling.df * v / scaling.dx[j]).abs())
        });
        scaling.df *= factor(norm);
    }
    if let Some((rows, cols, vals)) = jac {
        let mut norms = vec![0.0f64; scaling.dg.len()];
        for k in 0..vals.len().min(rows.len()).min(cols.len()) {
            let (r, c) = (rows[k], cols[k]);
            if r < norms.len() && c < scaling.dx.len() {
                norms[r] = norms[r].max((scaling.dg[r] * vals[k] / scaling.dx[c]).abs());
            }
        }
        for (d, n) in scaling.dg.iter_mut().zip(&norms) {
            *d *= factor(*n);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_gradients_are_scaled_to_max_gradient() {
        let mut s = Scaling {
            dx: vec![1.0, 2.0],
            dg: vec![1.0, 1.0],
            df: 1.0,
        };
        let settings = Settings::default();
        gradient_scaling(
            &mut s,
            &settings,
            Some(&[1000.0, 10.0]),
            Some((&[0, 1, 1], &[0, 0, 1], &[5.0, 400.0, 1.0])),
        );
        assert!((s.df - 0.1).abs() < 1e-15);
        assert_eq!(s.dg[0], 1.0);
        assert!((s.dg[1] - 0.25).abs() < 1e-15);
        // The variable factor divides the gradient: 400 / dx[0] = 400.
        let mut s2 = Scaling {
            dx: vec![4.0],
            dg: vec![1.0],
            df: 1.0,
        };
        gradient_scaling(
            &mut s2,
            &settings,
            Some(&[800.0]),
            Some((&[0], &[0], &[400.0])),
        );
        assert!((s2.df - 0.5).abs() < 1e-15);
        assert_eq!(s2.dg[0], 1.0);
    }

    #[test]
    fn failed_evaluation_keeps_user_factors() {
        let mut s = Scaling {
            dx: vec![1.0],
            dg: vec![3.0],
            df: 2.0,
        };
        gradient_scaling(&mut s, &Settings::default(), None, None);
        assert_eq!((s.df, s.dg[0]), (2.0, 3.0));
    }
}
