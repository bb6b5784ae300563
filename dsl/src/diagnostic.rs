//! Diagnostics: one enum, [`Diagnostic`], with a span in every variant, and
//! one function, [`render`], that turns any of them into the text a user reads
//! (`file:line:col: error: message`, the source line, a caret under the place,
//! secondary labels and notes), through codespan-reporting.
//!
//! The checker collects diagnostics; nothing here decides what is an error.

use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label};
use codespan_reporting::term::{self, Config, DisplayStyle};
use serde::Serialize;

use crate::source::{SourceMap, Span};
use crate::units::Dim;

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// The input is rejected.
    Error,
    /// The input is accepted, but something is probably wrong.
    Warning,
}

/// Everything the front end can report. Every variant has a `span`.
#[derive(Clone, Debug, PartialEq)]
pub enum Diagnostic {
    /// The text does not follow the grammar.
    Syntax {
        /// Where parsing stopped.
        span: Span,
        /// What would have been accepted.
        expected: Vec<String>,
        /// What was found.
        found: String,
    },
    /// An imported file could not be read.
    Io {
        /// The import statement (or the start of the root file).
        span: Span,
        /// The path.
        path: String,
        /// The system's message.
        message: String,
    },
    /// A file imports itself, directly or not.
    ImportCycle {
        /// The import that closes the cycle.
        span: Span,
        /// The file.
        path: String,
    },
    /// A unit name that is not in the vocabulary.
    UnknownUnit {
        /// The name.
        span: Span,
        /// The name as written.
        name: String,
    },
    /// A declaration in a scaled unit (`deg`, `km`): values are stored in SI.
    NonSiUnit {
        /// The unit.
        span: Span,
        /// The unit as written.
        unit: String,
        /// The SI unit to use.
        si: Dim,
    },
    /// A name that nothing declares.
    Undeclared {
        /// The use.
        span: Span,
        /// The name.
        name: String,
        /// A close declared name.
        suggestion: Option<String>,
        /// Extra advice.
        hint: Option<String>,
    },
    /// A name declared twice in one scope.
    Duplicate {
        /// The second declaration.
        span: Span,
        /// The name.
        name: String,
        /// The first declaration.
        previous: Span,
    },
    /// A local name hides an outer declaration.
    Shadowed {
        /// The inner declaration.
        span: Span,
        /// The name.
        name: String,
        /// The outer declaration.
        outer: Span,
    },
    /// A function-local `let` used before its definition.
    UsedBeforeDefined {
        /// The use.
        span: Span,
        /// The name.
        name: String,
        /// The definition.
        defined: Span,
    },
    /// `let`s that depend on themselves.
    CyclicLet {
        /// The first `let` of the cycle.
        span: Span,
        /// The names around the cycle.
        cycle: Vec<String>,
    },
    /// A function that calls itself, directly or not (it could never be inlined).
    RecursiveFunction {
        /// The function.
        span: Span,
        /// The names around the cycle.
        cycle: Vec<String>,
    },
    /// A call with the wrong number of arguments.
    Arity {
        /// The call.
        span: Span,
        /// The function.
        name: String,
        /// How many it takes.
        expected: String,
        /// How many were given.
        found: usize,
    },
    /// A call of something that is not a function.
    NotAFunction {
        /// The call.
        span: Span,
        /// The name.
        name: String,
        /// What the name is.
        what: &'static str,
    },
    /// A function name used as a value.
    NotAValue {
        /// The use.
        span: Span,
        /// The name.
        name: String,
    },
    /// The two operands of `+`, `-`, a comparison, `min`, ... have different units.
    UnitMismatch {
        /// The whole operation.
        span: Span,
        /// What the operation does ("add", "compare", ...).
        op: String,
        /// Left operand.
        left_span: Span,
        /// Its unit.
        left: Dim,
        /// Right operand.
        right_span: Span,
        /// Its unit.
        right: Dim,
    },
    /// An expression whose unit is not the one its place requires.
    UnitExpected {
        /// The expression.
        span: Span,
        /// What requires it ("the argument of `sin`").
        context: String,
        /// The required unit.
        expected: Dim,
        /// The inferred unit.
        found: Dim,
        /// Extra advice.
        hint: Option<String>,
    },
    /// The two sides of an equation have different units.
    EquationUnits {
        /// The equation.
        span: Span,
        /// Left side.
        lhs_span: Span,
        /// Its unit.
        lhs: Dim,
        /// Right side.
        rhs_span: Span,
        /// Its unit.
        rhs: Dim,
    },
    /// A power of a quantity with units whose exponent is not a constant number.
    NonConstantExponent {
        /// The exponent.
        span: Span,
        /// The unit of the base.
        base: Dim,
    },
    /// A condition (comparison, `and`, ...) used where a number is needed, or the reverse.
    KindMismatch {
        /// The expression.
        span: Span,
        /// "a number" or "a condition".
        expected: &'static str,
    },
    /// `der()` of something that is not a state.
    DerOfNonState {
        /// The use.
        span: Span,
        /// The name.
        name: String,
        /// What it is.
        what: &'static str,
    },
    /// `der()` where no time derivative exists (functions, bounds, problems).
    DerNotAllowed {
        /// The use.
        span: Span,
        /// Where it was written.
        context: &'static str,
    },
    /// A state that no equation differentiates.
    StateWithoutDer {
        /// The declaration.
        span: Span,
        /// The name.
        name: String,
    },
    /// Equations and unknowns do not balance.
    EquationCount {
        /// The model name.
        span: Span,
        /// The model.
        model: String,
        /// Number of equations.
        equations: usize,
        /// Number of states.
        states: usize,
        /// Number of algebraic unknowns.
        algebraics: usize,
    },
    /// An unknown that no equation determines (structural analysis).
    Undetermined {
        /// The declaration.
        span: Span,
        /// The unknown (`der(x)` for a state).
        name: String,
        /// The model.
        model: String,
    },
    /// An equation that determines nothing new (structural analysis).
    Redundant {
        /// The equation.
        span: Span,
        /// The model.
        model: String,
    },
    /// `override` of something not inherited.
    BadOverride {
        /// The `override` item.
        span: Span,
        /// The name.
        name: String,
    },
    /// An inherited name declared again without `override`.
    NeedsOverride {
        /// The new declaration.
        span: Span,
        /// The name.
        name: String,
        /// The inherited declaration.
        inherited: Span,
    },
    /// An override of a different kind of item.
    OverrideKind {
        /// The override.
        span: Span,
        /// The name.
        name: String,
        /// Kind inherited.
        inherited: &'static str,
        /// Kind given.
        given: &'static str,
    },
    /// `extends` that loops back.
    ExtendsCycle {
        /// The `extends`.
        span: Span,
        /// The model.
        model: String,
    },
    /// An attribute the declaration does not take.
    UnknownAttribute {
        /// The key.
        span: Span,
        /// The key as written.
        name: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// An expression that must be known before solving refers to an unknown.
    NotConstant {
        /// The offending name.
        span: Span,
        /// Where a constant was needed.
        context: &'static str,
        /// The name.
        name: String,
    },
    /// A value that is out of its allowed range (`min > max`, a non-positive radius...).
    BadValue {
        /// The value.
        span: Span,
        /// What is wrong.
        message: String,
    },
    /// A statement that contradicts a declaration or another statement (an
    /// `initial` value outside the variable's `min`/`max` or a `bound`, a
    /// `set` value outside the parameter's valid range, a model variable
    /// named like one a track adds).
    ValueConflict {
        /// The value.
        span: Span,
        /// What is wrong.
        message: String,
        /// The declaration or statement it contradicts.
        other: Span,
        /// What that is.
        other_label: String,
    },
    /// Input nested deeper than the front end or the compiler accepts
    /// (lets and function calls inlined).
    TooDeep {
        /// The expression, let or function.
        span: Span,
        /// What is too deep.
        what: String,
        /// How deep it is.
        depth: usize,
        /// The limit.
        limit: usize,
        /// What the depth counts ("levels", "functions").
        unit: &'static str,
    },
    /// A construct the checker accepts in the language but the solver does
    /// not run (yet).
    Unsupported {
        /// The construct.
        span: Span,
        /// What is not supported.
        message: String,
        /// What to write instead.
        help: String,
    },
    /// A constraint like `a <= b >= c`.
    ConstraintShape {
        /// The constraint.
        span: Span,
        /// What is wrong.
        message: String,
    },
    /// A name of the wrong kind in a problem statement (`fix` of a state, ...).
    WrongKind {
        /// The name.
        span: Span,
        /// The name as written.
        name: String,
        /// What it must be.
        expected: &'static str,
        /// What it is.
        found: &'static str,
    },
    /// A required statement is missing.
    Missing {
        /// The enclosing block.
        span: Span,
        /// What is missing.
        what: String,
    },
    /// A name that is not one of a fixed set (scheme, controls, ...).
    UnknownChoice {
        /// The name.
        span: Span,
        /// What it names.
        what: &'static str,
        /// The name as written.
        name: String,
        /// The choices.
        choices: &'static str,
    },
    /// A track file (`csv`) is not a usable centre line: a bad row, a bad
    /// point, or a curve that fails a check.
    TrackFile {
        /// The place in the track file (the `csv` statement when the error
        /// has no line of its own).
        span: Span,
        /// What is wrong.
        message: String,
        /// The `csv` statement that names the file.
        statement: Span,
        /// A second place the error involves, with what it is.
        related: Option<(Span, String)>,
    },
    /// `guess from` problems that loop.
    GuessCycle {
        /// The guess statement.
        span: Span,
        /// The problem.
        problem: String,
    },
    /// A parameter nothing uses (warning).
    UnusedParameter {
        /// The declaration.
        span: Span,
        /// The name.
        name: String,
    },
    /// A `let` nothing uses (warning).
    UnusedLet {
        /// The declaration.
        span: Span,
        /// The name.
        name: String,
    },
    /// A control no equation uses (warning).
    UnusedControl {
        /// The declaration.
        span: Span,
        /// The name.
        name: String,
    },
}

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
            | GuessCycle { span, .. }
            | UnusedParameter { span, .. }
            | UnusedLet { span, .. }
            | UnusedControl { span, .. } => *span,
        }
    }

    /// Error or warning.
    pub fn severity(&self) -> Severity {
        match self {
            Diagnostic::UnusedParameter { .. }
            | Diagnostic::UnusedLet { .. }
            | Diagnostic::UnusedControl { .. } => Severity::Warning,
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
            GuessCycle { .. } => "guess-cycle",
            UnusedParameter { .. } => "unused-parameter",
            UnusedLet { .. } => "unused-let",
            UnusedControl { .. } => "unused-control",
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
            TrackFile { message, .. } => message.clone(),
            GuessCycle { problem, .. } => format!("the `guess from` chain of `{problem}` loops back to it"),
            UnusedParameter { name, .. } => format!("parameter `{name}` is never used"),
            UnusedLet { name, .. } => format!("`let {name}` is never used"),
            UnusedControl { name, .. } => format!("control `{name}` is never used"),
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

/// Renders one diagnostic as `file:line:col: severity: message`, then the
/// source with a caret under the place, secondary labels and notes.
pub fn render(d: &Diagnostic, sources: &SourceMap) -> String {
    let sev = match d.severity() {
        Severity::Error => codespan_reporting::diagnostic::Severity::Error,
        Severity::Warning => codespan_reporting::diagnostic::Severity::Warning,
    };
    let span = d.span();
    let (primary, secondary) = d.labels();
    let mut labels = vec![Label::primary(span.file, span.range()).with_message(primary)];
    labels.extend(
        secondary
            .into_iter()
            .map(|(s, m)| Label::secondary(s.file, s.range()).with_message(m)),
    );
    let cs = CsDiagnostic::new(sev)
        .with_message(d.message())
        .with_labels(labels)
        .with_notes(d.notes());
    let short = Config {
        display_style: DisplayStyle::Short,
        ..Config::default()
    };
    let header = term::emit_into_string(&short, sources, &cs)
        .unwrap_or_default()
        .trim_end()
        .to_string();
    let body = term::emit_into_string(&Config::default(), sources, &cs).unwrap_or_default();
    let body = body
        .split_once('\n')
        .map(|(_, rest)| rest.to_string())
        .unwrap_or_default();
    let header = if header.is_empty() {
        format!("{}: {}", sources.location(span), d.message())
    } else {
        header
    };
    format!("{header}\n{body}")
}

/// Renders a list, errors and warnings in source order, with a closing count.
pub fn render_all(ds: &[Diagnostic], sources: &SourceMap) -> String {
    let mut out = String::new();
    for d in ds {
        out.push_str(&render(d, sources));
    }
    out
}

/// A diagnostic as data, for `vdm check --json`.
#[derive(Clone, Debug, Serialize)]
pub struct JsonDiagnostic {
    /// `error` or `warning`.
    pub severity: Severity,
    /// The kind's stable name.
    pub code: &'static str,
    /// The message.
    pub message: String,
    /// The file.
    pub file: String,
    /// 1-based line of the start.
    pub line: usize,
    /// 1-based column of the start.
    pub column: usize,
    /// 1-based line of the end.
    pub end_line: usize,
    /// 1-based column of the end.
    pub end_column: usize,
    /// Notes and help.
    pub notes: Vec<String>,
}

/// Converts a diagnostic to its JSON form.
pub fn to_json(d: &Diagnostic, sources: &SourceMap) -> JsonDiagnostic {
    let span = d.span();
    let f = sources.file(span.file);
    let (line, column) = f.line_col(span.start as usize);
    let (end_line, end_column) = f.line_col(span.end as usize);
    JsonDiagnostic {
        severity: d.severity(),
        code: d.code(),
        message: d.message(),
        file: f.name.clone(),
        line,
        column,
        end_line,
        end_column,
        notes: d.notes(),
    }
}
