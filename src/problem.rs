//! From a checked `problem` block to the runtime's numeric [`OcpSpec`]:
//! parameter values (defaults, a parameter file, the problem's `set`),
//! evaluated boundary conditions and bounds, held controls as functions of
//! time, objective terms, the track and the grid.

use std::sync::Arc;

use vdm_dsl::check::consteval::{eval, eval_with};
use vdm_dsl::checked::{self, CExpr, FinalTime as CFinalTime, Objective, Program, Ref, Segment};
use vdm_runtime::collocation::{
    Bounds, Condition, ControlFn, ControlInterpolation, FinalTime, HeldControl, ObjectiveTerm,
    OcpSpec, Scheme, TrackSpec,
};
use vdm_runtime::track::{Piece, Track, TrackDef};

/// The scheme of a name as the language writes it.
pub fn scheme(name: &str) -> Option<Scheme> {
    Scheme::ALL.into_iter().find(|s| s.name() == name)
}

fn value(e: &CExpr, params: &[f64], what: &str) -> Result<f64, String> {
    let v = eval(e, params).map_err(|_| format!("{what} cannot be evaluated before solving"))?;
    if v.is_nan() {
        return Err(format!("{what} evaluates to NaN"));
    }
    Ok(v)
}

fn condition(b: &checked::Bound, params: &[f64]) -> Result<Condition, String> {
    let lo = value(&b.lower, params, &format!("the condition on `{}`", b.name))?;
    if b.fixed {
        return Ok(Condition::Fixed(lo));
    }
    let hi = value(&b.upper, params, &format!("the condition on `{}`", b.name))?;
    Ok(Condition::Bounded {
        lower: lo,
        upper: hi,
    })
}

/// Parameter values of a problem's model: defaults, then `file` overrides, then `set`.
pub fn parameter_values(
    program: &Program,
    pr: &checked::Problem,
    file: Option<&std::path::Path>,
) -> Result<Vec<f64>, String> {
    set_values(program, pr, file_values(program, pr, file)?)
}

/// Parameter values of a problem's model before its `set`: defaults, then
/// `file` overrides (the file read here; see [`file_values_of_text`]).
pub fn file_values(
    program: &Program,
    pr: &checked::Problem,
    file: Option<&std::path::Path>,
) -> Result<Vec<f64>, String> {
    let text = match file {
        Some(f) => Some(crate::params::read_file(f).map_err(|e| e.to_string())?),
        None => None,
    };
    file_values_of_text(program, pr, file.zip(text.as_deref()))
}

/// As [`file_values`] with the file's text already read (`(path, text)`):
/// a caller that needs the values of several problems reads a file once,
/// so that every problem sees the same values, also from a pipe. (The
/// chain refuses a value for a parameter that the problem solved `set`s,
/// [`check_file_against_set`], once for that problem.)
pub fn file_values_of_text(
    program: &Program,
    pr: &checked::Problem,
    file: Option<(&std::path::Path, &str)>,
) -> Result<Vec<f64>, String> {
    let m = &program.models[pr.model];
    let mut values: Vec<f64> = m.params.iter().map(|p| p.default).collect();
    if let Some((f, text)) = file {
        let known: Vec<String> = program.params.iter().map(|p| p.key.clone()).collect();
        crate::params::apply_text(
            &f.display().to_string(),
            text,
            &m.params,
            &known,
            &mut values,
        )
        .map_err(|e| e.to_string())?;
    }
    Ok(values)
}

/// Refuses a parameter file (`(path, text)`) that gives a value for a
/// parameter the problem `pr` `set`s: the `set` would override it, and the
/// result would be that of the problem's value, not the file's, without a
/// word (`vdm sweep` refuses to sweep such a parameter for the same
/// reason). Checked for the problem solved, not for the earlier steps of
/// its chain: their `set`s are the chain's continuation (the pedal
/// complementarity relaxed in `corner90_lsd_relaxed`), while the file's
/// value holds in the problem asked for.
pub fn check_file_against_set(
    program: &Program,
    pr: &checked::Problem,
    (file, text): (&std::path::Path, &str),
) -> Result<(), String> {
    if pr.set.is_empty() {
        return Ok(());
    }
    let shown = file.display().to_string();
    let keys = crate::params::keys_of_text(&shown, text).map_err(|e| e.to_string())?;
    let m = &program.models[pr.model];
    for (i, _) in &pr.set {
        let p = &m.params[*i];
        if keys.contains(&p.key) {
            return Err(crate::params::ParamError::BadValue {
                file: shown,
                key: p.key.clone(),
                message: format!(
                    "problem `{}` sets `{}` (`set`): the file's value would be overridden; \
                     remove it from the file, or solve a problem without that `set`",
                    pr.name, p.name
                ),
            }
            .to_string());
        }
    }
    Ok(())
}

/// `values` with the problem's `set`s applied (each evaluated with the
/// values before any of them).
pub fn set_values(
    program: &Program,
    pr: &checked::Problem,
    mut values: Vec<f64>,
) -> Result<Vec<f64>, String> {
    let m = &program.models[pr.model];
    let before = values.clone();
    for (i, e) in &pr.set {
        let v = value(e, &before, &format!("`set {}`", m.params[*i].name))?;
        values[*i] = v;
    }
    Ok(values)
}

/// Builds the numeric problem; `intervals` and `scheme` override the problem's.
pub fn ocp_spec(
    program: &Program,
    pr: &checked::Problem,
    params: &[f64],
    intervals: Option<usize>,
    scheme_override: Option<Scheme>,
) -> Result<OcpSpec, String> {
    let m = &program.models[pr.model];
    let sch = match scheme_override {
        Some(s) => s,
        None => scheme(&pr.scheme).ok_or_else(|| format!("unknown scheme `{}`", pr.scheme))?,
    };
    let mut spec = OcpSpec::new(pr.name.clone(), intervals.unwrap_or(pr.intervals), sch);
    spec.controls = if pr.controls == "linear" {
        ControlInterpolation::PiecewiseLinear
    } else {
        ControlInterpolation::PiecewiseConstant
    };
    let guess_speed = match &pr.guess {
        checked::Guess::Centerline(Some(v)) => Some(*v),
        _ => None,
    };
    spec.final_time = match pr.time {
        CFinalTime::Free => FinalTime::Free { guess: None },
        CFinalTime::Fixed(t) => FinalTime::Fixed(t),
        CFinalTime::Range(a, b) => FinalTime::Bounded {
            lower: a,
            upper: b,
            guess: None,
        },
    };
    if let Some(v) = guess_speed {
        spec.guess_speed = v;
    }
    for (i, p) in m.params.iter().enumerate() {
        spec.parameters.insert(p.key.clone(), params[i]);
    }
    // A freed parameter is a state of the model (`lower::lower`), bounded
    // to its range.
    for b in pr.bounds.iter().chain(&pr.optimize) {
        let lo = value(&b.lower, params, &format!("the bound on `{}`", b.name))?;
        let hi = value(&b.upper, params, &format!("the bound on `{}`", b.name))?;
        spec.bounds.insert(
            b.name.clone(),
            Bounds {
                lower: lo,
                upper: hi,
            },
        );
    }
    for b in &pr.initial {
        spec.initial.insert(b.name.clone(), condition(b, params)?);
    }
    for b in &pr.final_ {
        spec.terminal.insert(b.name.clone(), condition(b, params)?);
    }
    for (i, e) in &pr.fixed {
        let name = m.controls[*i].name.clone();
        let uses_time = e.refs().contains(&Ref::Time);
        let held = if uses_time {
            let (e, p) = (e.clone(), params.to_vec());
            // Checked: the expression only names `time` and parameters.
            let f = move |t: f64| {
                eval_with(&e, &|r| match r {
                    Ref::Time => Some(t),
                    Ref::Param(k) => p.get(k).copied(),
                    _ => None,
                })
                .unwrap_or(f64::NAN)
            };
            HeldControl::Function(ControlFn(Arc::new(f)))
        } else {
            HeldControl::Constant(value(e, params, &format!("`fix {name}`"))?)
        };
        spec.held.insert(name, held);
    }
    let mut objective = Vec::new();
    for (k, o) in pr.objective.iter().enumerate() {
        objective.push(match o {
            Objective::FinalTime(w) => ObjectiveTerm::FinalTime { weight: *w },
            Objective::Integral(w, _) => ObjectiveTerm::Integral {
                row: format!("integral{}", k + 1),
                weight: *w,
            },
            Objective::Rate(w, i) => ObjectiveTerm::ControlRate {
                control: m.controls[*i].name.clone(),
                weight: *w,
            },
            Objective::Terminal(w, CExpr::Ref(Ref::State(i))) => ObjectiveTerm::Final {
                state: m.states[*i].name.clone(),
                weight: *w,
            },
            Objective::Terminal(..) => {
                return Err(
                    "`terminal(...)` of anything but a state (the checker refuses it; \
                     reached only with an unchecked program)"
                        .into(),
                )
            }
        });
    }
    spec.objective = objective;
    if let Some((ti, x, y)) = &pr.track {
        let t = &program.tracks[*ti];
        let track = if let Some(c) = &t.csv {
            // Read, smoothed and validated by the checker from the file's points.
            c.track.clone()
        } else {
            let pieces = t
                .segments
                .iter()
                .map(|s| match s {
                    Segment::Straight(l) => Piece::Straight { length: *l },
                    Segment::Arc { radius, angle } => Piece::Arc {
                        radius: *radius,
                        angle: *angle,
                    },
                })
                .collect();
            let def = TrackDef {
                start: [t.start.0, t.start.1],
                heading: t.heading,
                pieces,
                width: t.width,
                margin: t.margin,
            };
            Track::new(def).map_err(|e| format!("track `{}`: {e}", t.name))?
        };
        let has = |n: &str| m.states.iter().any(|v| v.name == n);
        spec.track = Some(TrackSpec {
            track,
            x: x.clone(),
            y: y.clone(),
            heading: has("psi").then(|| "psi".to_string()),
            speed: has("u").then(|| "u".to_string()),
        });
    }
    if pr.independent == checked::Independent::Space {
        crate::spatial::apply(&mut spec, program, pr)?;
    }
    Ok(spec)
}
