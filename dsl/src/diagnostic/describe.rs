//! What a diagnostic says: its span, severity, stable code, message, labels
//! and notes.

use super::{Diagnostic, Severity};
use crate::source::Span;

impl Diagnostic {
    /// The place the diagnostic is about.
    pub fn span(&self) -> Span {
        use Diagnostic::*;
        match self {
            Syntax { span, .. }
            | Io { span, .. }
            | ImportCycle { span, .. }
            | UnknownUnit { span, .. }
            | NonSiUnit { span, .. }
            | Undeclared { span, .. }
            | Duplicate { span, .. }
            | Shadowed { span, .. }
            | UsedBeforeDefined { span, .. }
            | CyclicLet { span, .. }
            | RecursiveFunction { span, .. }
            | Arity { span, .. }
            | NotAFunction { span, .. }
            | NotAValue { span, .. }
            | UnitMismatch { span, .. }
            | UnitExpected { span, .. }
            | EquationUnits { span, .. }
            | NonConstantExponent { span, .. }
            | KindMismatch { span, .. }
            | DerOfNonState { span, .. }
            | DerNotAllowed { span, .. }
            | StateWithoutDer { span, .. }
            | EquationCount { span, .. }
            | Undetermined { span, .. }
            | Redundant { span, .. }
            | BadOverride { span, .. }
            | NeedsOverride { span, .. }
            | OverrideKind { span, .. }
            | ExtendsCycle { span, .. }
            | UnknownAttribute { span, .. }
            | NotConstant { span, .. }
            | BadValue { span, .. }
            | ValueConflict { span, .. }
            | TooDeep { span, .. }
            | Unsupported { span, .. }
            | ConstraintShape { span, .. }
            | WrongKind { span, .. }
            | Missing { span, .. }
            | UnknownChoice { span, .. }
            | TrackFile { span, .. }
            | TrackShape { span, .. }
            | GuessCycle { span, .. }
            | UnusedParameter { span, .. }
            | UnusedLet { span, .. }
            | UnusedControl { span, .. }
            | StateConstraintOffNodes { span, .. }
            | CoarseMesh { span, .. }
            | GuessTrack { span, .. } => *span,
        }
    }

    /// Error or warning.
    pub fn severity(&self) -> Severity {
        match self {
            Diagnostic::UnusedParameter { .. }
            | Diagnostic::UnusedLet { .. }
            | Diagnostic::UnusedControl { .. }
            | Diagnostic::StateConstraintOffNodes { .. }
            | Diagnostic::CoarseMesh { .. }
            | Diagnostic::GuessTrack { .. }
            | Diagnostic::TrackShape { .. } => Severity::Warning,
            _ => Severity::Error,
        }
    }

    /// A stable short name of the kind, for machines.
    pub fn code(&self) -> &'static str {
        use Diagnostic::*;
        match self {
            Syntax { .. } => "syntax",
            Io { .. } => "io",
            ImportCycle { .. } => "import-cycle",
            UnknownUnit { .. } => "unknown-unit",
            NonSiUnit { .. } => "non-si-unit",
            Undeclared { .. } => "undeclared",
            Duplicate { .. } => "duplicate",
            Shadowed { .. } => "shadowed",
            UsedBeforeDefined { .. } => "used-before-defined",
            CyclicLet { .. } => "cyclic-let",
            RecursiveFunction { .. } => "recursive-function",
            Arity { .. } => "arity",
            NotAFunction { .. } => "not-a-function",
            NotAValue { .. } => "not-a-value",
            UnitMismatch { .. } => "unit-mismatch",
            UnitExpected { .. } => "unit-expected",
            EquationUnits { .. } => "equation-units",
            NonConstantExponent { .. } => "non-constant-exponent",
            KindMismatch { .. } => "kind-mismatch",
            DerOfNonState { .. } => "der-of-non-state",
            DerNotAllowed { .. } => "der-not-allowed",
            StateWithoutDer { .. } => "state-without-der",
            EquationCount { .. } => "equation-count",
            Undetermined { .. } => "undetermined",
            Redundant { .. } => "redundant",
            BadOverride { .. } => "bad-override",
            NeedsOverride { .. } => "needs-override",
            OverrideKind { .. } => "override-kind",
            ExtendsCycle { .. } => "extends-cycle",
            UnknownAttribute { .. } => "unknown-attribute",
            NotConstant { .. } => "not-constant",
            BadValue { .. } => "bad-value",
            ValueConflict { .. } => "conflict",
            TooDeep { .. } => "too-deep",
            Unsupported { .. } => "unsupported",
            ConstraintShape { .. } => "constraint-shape",
            WrongKind { .. } => "wrong-kind",
            Missing { .. } => "missing",
            UnknownChoice { .. } => "unknown-choice",
            TrackFile { .. } => "track-file",
            TrackShape { .. } => "track-shape",
            GuessCycle { .. } => "guess-cycle",
            UnusedParameter { .. } => "unused-parameter",
            UnusedLet { .. } => "unused-let",
            UnusedControl { .. } => "unused-control",
            StateConstraintOffNodes { .. } => "state-constraint-off-nodes",
            CoarseMesh { .. } => "coarse-mesh",
            GuessTrack { .. } => "guess-track",
        }
    }

    /// The one-line message.
    pub fn message(&self) -> String {
        use Diagnostic::*;
        match self {
            Syntax { expected, found, .. } => {
                if expected.is_empty() && (found.starts_with('`') || found.starts_with("end ")) {
                    format!("unexpected {found}")
                } else if expected.is_empty() {
                    format!("found {found}")
                } else {
                    format!("expected {}, found {found}", or_list(expected))
                }
            }
            Io { path, message, .. } => format!("cannot read `{path}`: {message}"),
            ImportCycle { path, .. } => format!("`{path}` imports itself"),
            UnknownUnit { name, .. } => format!("unknown unit `{name}`"),
            NonSiUnit { unit, si, .. } => format!("declarations are in SI units: use `{si}` instead of `{unit}`"),
            Undeclared { name, .. } => format!("`{name}` is not declared"),
            Duplicate { name, .. } => format!("`{name}` is declared twice"),
            Shadowed { name, .. } => format!("`{name}` shadows an outer declaration"),
            UsedBeforeDefined { name, .. } => format!("`{name}` is used before its definition"),
            CyclicLet { cycle, .. } => format!("`let` definitions depend on themselves: {}", cycle.join(" -> ")),
            RecursiveFunction { cycle, .. } => format!("functions call themselves: {}", cycle.join(" -> ")),
            Arity { name, expected, found, .. } => {
                format!("`{name}` takes {expected} argument{}, but {found} {} given", plural(expected), if *found == 1 { "was" } else { "were" })
            }
            NotAFunction { name, what, .. } => format!("`{name}` is a {what}, not a function"),
            NotAValue { name, .. } => format!("`{name}` is a function; call it with arguments"),
            UnitMismatch { op, left, right, .. } => format!("cannot {op} `{left}` and `{right}`"),
            UnitExpected { context, expected, found, .. } if expected.is_one() => {
                format!("{context} must be dimensionless, but this is in `{found}`")
            }
            UnitExpected { context, expected, found, .. } => {
                format!("{context} must be in `{expected}`, but this is in `{found}`")
            }
            EquationUnits { lhs, rhs, .. } => format!("the two sides of this equation differ in units: `{lhs}` = `{rhs}`"),
            NonConstantExponent { base, .. } => {
                format!("the exponent of a quantity in `{base}` must be a constant fraction with a small denominator (2, 1/2, 3/2, ...)")
            }
            KindMismatch { expected, .. } => format!("expected {expected} here"),
            DerOfNonState { name, what, .. } => format!("`der({name})`: `{name}` is a {what}, not a state"),
            DerNotAllowed { context, .. } => format!("`der()` is not allowed in {context}"),
            StateWithoutDer { name, .. } => format!("state `{name}` never appears under `der()`"),
            EquationCount { model, equations, states, algebraics, .. } => format!(
                "model `{model}` has {equations} equation{} for {} unknown{} ({states} state{}, {algebraics} algebraic)",
                if *equations == 1 { "" } else { "s" },
                states + algebraics,
                if states + algebraics == 1 { "" } else { "s" },
                if *states == 1 { "" } else { "s" },
            ),
            Undetermined { name, model, .. } => format!("`{name}` is not determined by any equation of `{model}`"),
            Redundant { model, .. } => format!("this equation of `{model}` is redundant: it determines no unknown that the others leave free"),
            BadOverride { name, .. } => format!("`override {name}`: nothing named `{name}` is inherited"),
            NeedsOverride { name, .. } => format!("`{name}` is inherited; write `override` to replace it"),
            OverrideKind { name, inherited, given, .. } => {
                format!("`{name}` is inherited as `{inherited}` and cannot be overridden by `{given}`")
            }
            ExtendsCycle { model, .. } => format!("`{model}` extends itself, directly or through others"),
            UnknownAttribute { name, allowed, .. } => format!("unknown attribute `{name}` (allowed: {allowed})"),
            NotConstant { context, name, .. } => format!("{context} must be known before solving, but `{name}` is not"),
            BadValue { message, .. } | ValueConflict { message, .. } => message.clone(),
            TooDeep { what, depth, limit, unit, .. } => {
                format!("nested too deeply: {what}: {depth} {unit} deep, at most {limit}")
            }
            Unsupported { message, .. } => message.clone(),
            ConstraintShape { message, .. } => message.clone(),
            WrongKind { name, expected, found, .. } => format!("`{name}` is a {found}, but {expected} is needed here"),
            Missing { what, .. } => format!("missing {what}"),
            UnknownChoice { what, name, choices, .. } => format!("unknown {what} `{name}` (known: {choices})"),
            TrackFile { message, .. } | TrackShape { message, .. } => message.clone(),
            GuessCycle { problem, .. } => format!("the `guess from` chain of `{problem}` loops back to it"),
            UnusedParameter { name, .. } => format!("parameter `{name}` is never used"),
            UnusedLet { name, .. } => format!("`let {name}` is never used"),
            UnusedControl { name, .. } => format!("control `{name}` is never used"),
            StateConstraintOffNodes { name, problem, scheme, .. } => format!(
                "`constraint {name}` depends on states alone, and problem `{problem}` ({scheme} scheme) imposes it at the collocation points, not at the nodes: the result's node values may exceed it by O(h), and a minimum time comes out optimistic"
            ),
            CoarseMesh { problem, track, intervals, length, spacing, .. } => format!(
                "problem `{problem}` has a grid of {intervals} interval{} of {length:.1} m on track `{track}`, whose points are {spacing:.1} m apart: the curvature between the nodes is not seen, and the result is a lap of a simpler track",
                if *intervals == 1 { "" } else { "s" }
            ),
            GuessTrack { problem, track, guess, guess_track, .. } => format!(
                "problem `{problem}` drives track `{track}` and starts from `{guess}`, which is solved on track `{guess_track}`: its solution is used by arc length, as a lap of another circuit"
            ),
        }
    }

    /// The label under the primary span, and secondary labels.
    pub fn labels(&self) -> (String, Vec<(Span, String)>) {
        use Diagnostic::*;
        match self {
            Syntax { .. } => ("here".into(), vec![]),
            Duplicate { previous, .. } => (
                "declared again here".into(),
                vec![(*previous, "first declared here".into())],
            ),
            Shadowed { outer, .. } => (
                "this declaration".into(),
                vec![(*outer, "hides this one".into())],
            ),
            UsedBeforeDefined { defined, .. } => {
                ("used here".into(), vec![(*defined, "defined here".into())])
            }
            UnitMismatch {
                left_span,
                left,
                right_span,
                right,
                ..
            } => (
                String::new(),
                vec![
                    (*left_span, format!("this is in `{left}`")),
                    (*right_span, format!("this is in `{right}`")),
                ],
            ),
            UnitExpected { found, .. } => (format!("in `{found}`"), vec![]),
            EquationUnits {
                lhs_span,
                lhs,
                rhs_span,
                rhs,
                ..
            } => (
                String::new(),
                vec![
                    (*lhs_span, format!("this side is in `{lhs}`")),
                    (*rhs_span, format!("this side is in `{rhs}`")),
                ],
            ),
            NeedsOverride { inherited, .. } => (
                "declared again here".into(),
                vec![(*inherited, "inherited from here".into())],
            ),
            Undetermined { .. } => ("declared here".into(), vec![]),
            TrackFile {
                span,
                statement,
                related,
                ..
            }
            | TrackShape {
                span,
                statement,
                related,
                ..
            } => {
                let mut v: Vec<(Span, String)> = related.iter().cloned().collect();
                if span != statement {
                    v.push((*statement, "the track file of this statement".into()));
                }
                (String::new(), v)
            }
            ValueConflict {
                other, other_label, ..
            } => (String::new(), vec![(*other, other_label.clone())]),
            _ => (String::new(), vec![]),
        }
    }

    /// Notes and help lines printed after the source.
    pub fn notes(&self) -> Vec<String> {
        use Diagnostic::*;
        match self {
            Undeclared { suggestion, hint, .. } => {
                let mut v = Vec::new();
                if let Some(s) = suggestion {
                    v.push(format!("help: a declaration with a similar name exists: `{s}`"));
                }
                if let Some(h) = hint {
                    v.push(format!("help: {h}"));
                }
                v
            }
            UnknownUnit { .. } => vec![format!("note: known units: {}", crate::units::KNOWN_UNITS)],
            UnitExpected { hint: Some(h), .. } => vec![format!("help: {h}")],
            UnitMismatch { .. } => vec!["note: a plain number takes the unit its place needs; a quantity written with units or names keeps its own".into()],
            EquationCount { .. } => vec!["note: every state needs one equation with `der()`, every algebraic unknown one more equation".into()],
            Redundant { .. } => vec!["note: found by matching equations to unknowns (der of states and algebraic unknowns)".into()],
            CyclicLet { .. } => vec!["note: a `let` is a definition; write an `algebraic` unknown and an `equation` for an implicit relation".into()],
            StateWithoutDer { .. } => vec!["help: declare it `algebraic`, or write a differential equation with `der()`".into()],
            NonSiUnit { .. } => vec!["help: write the value with its unit instead, e.g. `90 deg` in an expression is converted to rad".into()],
            TooDeep { unit: "levels", .. } => vec!["note: the compiler inlines every `let` where it is used and every function call, so their depths add up; a long sum is best split into `let`s that are added at the end".into()],
            TooDeep { unit: "functions", .. } => vec!["note: the compiler inlines every call of a user function".into()],
            Unsupported { help, .. } => vec![format!("help: {help}")],
            CoarseMesh { spacing, .. } => vec![format!(
                "help: use intervals of at most {:.0} m ({} times the points' spacing); docs/models.md has a mesh study of the reference laps",
                crate::checked::COARSE_MESH_FACTOR * spacing,
                crate::checked::COARSE_MESH_FACTOR
            )],
            GuessTrack { guess, track, .. } => vec![format!(
                "help: start from a problem on `{track}`: e.g. `problem P extends {guess} {{ track {track}; }}` and `guess from P;` (and so on down the chain)"
            )],
            StateConstraintOffNodes { .. } => vec!["help: a state's `min`/`max` or a problem's `bound` holds at every node and point; or use `scheme trapezoidal;` or `scheme hermite_simpson;`, whose points include the nodes".into()],
            UnknownAttribute { .. } | NotConstant { .. } => vec![],
            _ => vec![],
        }
    }
}

fn plural(expected: &str) -> &'static str {
    if expected == "1" {
        ""
    } else {
        "s"
    }
}

fn or_list(items: &[String]) -> String {
    match items.len() {
        0 => String::new(),
        1 => items[0].clone(),
        n => format!("{} or {}", items[..n - 1].join(", "), items[n - 1]),
    }
}
