//! Diagnostics: one enum, [`Diagnostic`], with a span in every variant, and
//! one function, [`render`], that turns any of them into the text a user reads
//! (`file:line:col: error: message`, the source line, a caret under the place,
//! secondary labels and notes), through codespan-reporting.
//!
//! The checker collects diagnostics; nothing here decides what is an error.

use serde::Serialize;

use crate::source::Span;
use crate::units::Dim;

mod describe;
mod output;

pub use output::{render, render_all, to_json, JsonDiagnostic};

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
    /// A track file that reads but whose smoothed curve is doubtful
    /// (warning): it strays from its points between sparse ones.
    TrackShape {
        /// The place in the track file (the `csv` statement when it has
        /// no line of its own).
        span: Span,
        /// What is doubtful.
        message: String,
        /// The `csv` statement that names the file.
        statement: Span,
        /// A second place it involves, with what it is.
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
    /// A constraint of states alone under a scheme without collocation
    /// points at the nodes (warning): it is not imposed there.
    StateConstraintOffNodes {
        /// The constraint.
        span: Span,
        /// Its name.
        name: String,
        /// A problem that solves it so, and its scheme.
        problem: String,
        /// The scheme.
        scheme: String,
    },
    /// A grid whose intervals are much longer than the spacing of a CSV
    /// track's points (warning): the curvature between the nodes is not
    /// seen, and the lap is of a simpler track.
    CoarseMesh {
        /// The `intervals` statement (or the problem).
        span: Span,
        /// The problem.
        problem: String,
        /// The track.
        track: String,
        /// The fewest intervals of the problem's grids.
        intervals: usize,
        /// Their length (m).
        length: f64,
        /// The mean spacing of the track's points (m).
        spacing: f64,
    },
    /// `guess from` a problem on another track (warning): its solution is
    /// used by arc length, which is a lap of another circuit.
    GuessTrack {
        /// The problem.
        span: Span,
        /// The problem.
        problem: String,
        /// Its track.
        track: String,
        /// The problem it starts from.
        guess: String,
        /// That problem's track.
        guess_track: String,
    },
}
