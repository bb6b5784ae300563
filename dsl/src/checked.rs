//! The checked program: what `check` hands to the compiler and to the CLI.
//! Every name is resolved to an index, every expression has a known unit,
//! every model balances and every problem refers to things that exist.
//!
//! Only `check` builds these values; the code generator accepts nothing else.

use crate::source::{SourceMap, Span};
use crate::units::Dim;

/// Built-in functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Builtin {
    /// `sin(x)`
    Sin,
    /// `cos(x)`
    Cos,
    /// `tan(x)`
    Tan,
    /// `atan(x)`
    Atan,
    /// `atan2(y, x)`
    Atan2,
    /// `exp(x)`
    Exp,
    /// `log(x)` (natural)
    Log,
    /// `sqrt(x)`
    Sqrt,
    /// `tanh(x)`
    Tanh,
    /// `abs(x)`
    Abs,
    /// `min(a, b)`
    Min,
    /// `max(a, b)`
    Max,
    /// `smin(a, b, eps)` = (a + b - sqrt((a - b)^2 + eps^2))/2
    Smin,
    /// `smax(a, b, eps)` = (a + b + sqrt((a - b)^2 + eps^2))/2
    Smax,
}

impl Builtin {
    /// Looks a name up.
    pub fn from_name(n: &str) -> Option<Builtin> {
        use Builtin::*;
        Some(match n {
            "sin" => Sin,
            "cos" => Cos,
            "tan" => Tan,
            "atan" => Atan,
            "atan2" => Atan2,
            "exp" => Exp,
            "log" => Log,
            "sqrt" => Sqrt,
            "tanh" => Tanh,
            "abs" => Abs,
            "min" => Min,
            "max" => Max,
            "smin" => Smin,
            "smax" => Smax,
            _ => return None,
        })
    }

    /// The name.
    pub fn name(self) -> &'static str {
        use Builtin::*;
        match self {
            Sin => "sin",
            Cos => "cos",
            Tan => "tan",
            Atan => "atan",
            Atan2 => "atan2",
            Exp => "exp",
            Log => "log",
            Sqrt => "sqrt",
            Tanh => "tanh",
            Abs => "abs",
            Min => "min",
            Max => "max",
            Smin => "smin",
            Smax => "smax",
        }
    }

    /// Number of arguments.
    pub fn arity(self) -> usize {
        match self {
            Builtin::Atan2 | Builtin::Min | Builtin::Max => 2,
            Builtin::Smin | Builtin::Smax => 3,
            _ => 1,
        }
    }
}

/// What a resolved name refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Ref {
    /// `model.states[i]`
    State(usize),
    /// `der(model.states[i])`
    Der(usize),
    /// `model.algebraics[i]`
    Algebraic(usize),
    /// `model.controls[i]`
    Control(usize),
    /// `model.params[i]` (or, inside a function, the program's global parameter `i` of `Program::params`)
    Param(usize),
    /// `model.lets[i]`
    Let(usize),
    /// The i-th argument of the enclosing function.
    Arg(usize),
    /// The i-th local `let` of the enclosing function.
    Local(usize),
    /// The problem's `time` (only in `fix`).
    Time,
}

/// Arithmetic and logic operators of checked expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Op {
    /// `a + b`
    Add,
    /// `a - b`
    Sub,
    /// `a * b`
    Mul,
    /// `a / b`
    Div,
    /// `a ^ b`
    Pow,
    /// `a < b`
    Lt,
    /// `a <= b`
    Le,
    /// `a > b`
    Gt,
    /// `a >= b`
    Ge,
    /// `a == b`
    Eq,
    /// `a != b`
    Ne,
    /// `a and b`
    And,
    /// `a or b`
    Or,
}

/// A checked expression: resolved names, SI values.
#[derive(Clone, Debug, PartialEq)]
pub enum CExpr {
    /// A number, in SI.
    Const(f64),
    /// A resolved name.
    Ref(Ref),
    /// `-a`
    Neg(Box<CExpr>),
    /// `not a`
    Not(Box<CExpr>),
    /// `a op b`
    Binary(Op, Box<CExpr>, Box<CExpr>),
    /// A built-in function.
    Builtin(Builtin, Vec<CExpr>),
    /// A user function: `Program::functions[i]` applied to arguments.
    Call(usize, Vec<CExpr>),
    /// `if c then a else b`
    If(Box<CExpr>, Box<CExpr>, Box<CExpr>),
}

impl CExpr {
    /// Every reference the expression makes, in order (with repeats).
    pub fn refs(&self) -> Vec<Ref> {
        fn go(e: &CExpr, out: &mut Vec<Ref>) {
            match e {
                CExpr::Const(_) => {}
                CExpr::Ref(r) => out.push(*r),
                CExpr::Neg(a) | CExpr::Not(a) => go(a, out),
                CExpr::Binary(_, a, b) => {
                    go(a, out);
                    go(b, out);
                }
                CExpr::Builtin(_, args) | CExpr::Call(_, args) => {
                    args.iter().for_each(|a| go(a, out))
                }
                CExpr::If(c, a, b) => {
                    go(c, out);
                    go(a, out);
                    go(b, out);
                }
            }
        }
        let mut out = Vec::new();
        go(self, &mut out);
        out
    }
}

/// A state, algebraic unknown or control.
#[derive(Clone, Debug, PartialEq)]
pub struct Var {
    /// Name.
    pub name: String,
    /// Unit (SI).
    pub unit: Dim,
    /// The unit as written.
    pub unit_text: String,
    /// Lower bound (SI), if any.
    pub min: Option<f64>,
    /// Upper bound (SI), if any.
    pub max: Option<f64>,
    /// Initial value or guess (SI), if any.
    pub start: Option<f64>,
    /// Typical magnitude, for scaling.
    pub nominal: Option<f64>,
    /// Description.
    pub doc: Option<String>,
    /// Declaration.
    pub span: Span,
}

/// A run-time parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Name used in expressions.
    pub name: String,
    /// Dotted key in parameter files (`chassis.m`).
    pub key: String,
    /// Unit (SI).
    pub unit: Dim,
    /// The unit as written.
    pub unit_text: String,
    /// Default value (SI).
    pub default: f64,
    /// Lower limit of allowed values, if declared.
    pub min: Option<f64>,
    /// Upper limit of allowed values, if declared.
    pub max: Option<f64>,
    /// Description.
    pub doc: Option<String>,
    /// Declaration.
    pub span: Span,
}

/// A named intermediate expression or a reported output.
#[derive(Clone, Debug, PartialEq)]
pub struct Named {
    /// Name.
    pub name: String,
    /// Unit (SI).
    pub unit: Dim,
    /// Definition.
    pub value: CExpr,
    /// Description.
    pub doc: Option<String>,
    /// Declaration.
    pub span: Span,
}

/// An implicit equation `lhs = rhs`.
#[derive(Clone, Debug, PartialEq)]
pub struct Equation {
    /// Label, or `eq<N>`.
    pub name: String,
    /// Left side.
    pub lhs: CExpr,
    /// Right side.
    pub rhs: CExpr,
    /// Unit of both sides.
    pub unit: Dim,
    /// The unknown the structural matching assigned to this equation.
    pub solves: Ref,
    /// Source.
    pub span: Span,
}

/// A path constraint `lower <= expr <= upper`.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// Label, or `c<N>`.
    pub name: String,
    /// The constrained expression.
    pub expr: CExpr,
    /// Unit of `expr`.
    pub unit: Dim,
    /// Lower bound (SI; `-inf` if none).
    pub lower: f64,
    /// Upper bound (SI; `inf` if none).
    pub upper: f64,
    /// Source.
    pub span: Span,
}

/// A user function, inlined by the compiler.
#[derive(Clone, Debug, PartialEq)]
pub struct Function {
    /// Name.
    pub name: String,
    /// Argument names and units.
    pub params: Vec<(String, Dim)>,
    /// Result unit.
    pub ret: Dim,
    /// Local definitions (`Ref::Local(i)`), in order.
    pub lets: Vec<CExpr>,
    /// The names of the local definitions.
    pub local_names: Vec<String>,
    /// The result.
    pub body: CExpr,
    /// Description.
    pub doc: Option<String>,
    /// Source.
    pub span: Span,
}

/// A checked model: a flat DAE after inheritance.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Name.
    pub name: String,
    /// The model it was derived from.
    pub extends: Option<String>,
    /// Description.
    pub doc: Option<String>,
    /// Differential states.
    pub states: Vec<Var>,
    /// Algebraic unknowns.
    pub algebraics: Vec<Var>,
    /// Controls.
    pub controls: Vec<Var>,
    /// The parameters the model uses, in declaration order.
    pub params: Vec<Param>,
    /// `let`s in an order where each comes after those it uses.
    pub lets: Vec<Named>,
    /// Outputs.
    pub outputs: Vec<Named>,
    /// Equations: as many as states plus algebraics.
    pub equations: Vec<Equation>,
    /// Path constraints.
    pub constraints: Vec<Constraint>,
    /// Source.
    pub span: Span,
}

impl Model {
    /// The name and unit of a reference, for printing.
    pub fn ref_name(&self, r: Ref) -> String {
        match r {
            Ref::State(i) => self
                .states
                .get(i)
                .map(|v| v.name.clone())
                .unwrap_or_default(),
            Ref::Der(i) => format!(
                "der({})",
                self.states.get(i).map(|v| v.name.as_str()).unwrap_or("?")
            ),
            Ref::Algebraic(i) => self
                .algebraics
                .get(i)
                .map(|v| v.name.clone())
                .unwrap_or_default(),
            Ref::Control(i) => self
                .controls
                .get(i)
                .map(|v| v.name.clone())
                .unwrap_or_default(),
            Ref::Param(i) => self
                .params
                .get(i)
                .map(|v| v.name.clone())
                .unwrap_or_default(),
            Ref::Let(i) => self.lets.get(i).map(|v| v.name.clone()).unwrap_or_default(),
            Ref::Arg(i) => format!("arg{i}"),
            Ref::Local(i) => format!("local{i}"),
            Ref::Time => "time".into(),
        }
    }
}

/// One piece of a track's centre line.
#[derive(Clone, Debug, PartialEq)]
pub enum Segment {
    /// A straight of this length (m).
    Straight(f64),
    /// An arc: radius (m) and signed angle (rad, positive = left).
    Arc {
        /// Centre-line radius.
        radius: f64,
        /// Angle swept, positive to the left.
        angle: f64,
    },
}

/// A checked track.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Name.
    pub name: String,
    /// Start point (m).
    pub start: (f64, f64),
    /// Start heading (rad from +X).
    pub heading: f64,
    /// Full road width (m); for a `csv` track the narrowest full width of the curve.
    pub width: f64,
    /// Distance the centre of gravity keeps from each edge (m).
    pub margin: f64,
    /// Pieces, in order.
    pub segments: Vec<Segment>,
    /// A centre line from a file instead of pieces, read and built.
    pub csv: Option<CsvTrack>,
    /// Every statement of the track was accepted (otherwise what depends on
    /// its shape, such as whether it is closed, is not judged).
    pub complete: bool,
    /// Source.
    pub span: Span,
}

/// A track whose centre line comes from a file: the path and the track built
/// from the file's points (it holds the points, closed or open, the
/// smoothing and the margin: see [`vdm_track::PointsDef`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CsvTrack {
    /// The file's path as written in the `csv` statement.
    pub path: String,
    /// The file as loaded (relative to the working directory), for messages.
    pub file: String,
    /// The smoothed centre line with its widths and margin.
    pub track: vdm_track::Track,
}

impl Track {
    /// Centre-line length (m): the sum of the pieces, or the length of the
    /// smoothed curve of a `csv` track.
    pub fn length(&self) -> f64 {
        if let Some(c) = &self.csv {
            return c.track.length();
        }
        self.segments
            .iter()
            .map(|s| match s {
                Segment::Straight(l) => *l,
                Segment::Arc { radius, angle } => radius * angle.abs(),
            })
            .sum()
    }

    /// Bounds `(lo, hi)` of the lateral offset `w` valid along the whole
    /// track: `±(width/2 - margin)` for pieces, the narrowest for a curve.
    pub fn w_bounds(&self) -> (f64, f64) {
        if let Some(c) = &self.csv {
            return c.track.w_bounds();
        }
        let room = self.width / 2.0 - self.margin;
        (-room, room)
    }
}

/// A boundary condition on one variable. The ends are expressions of the
/// model's parameters (evaluate them with the run's parameter values).
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The variable (a model variable, or `s`/`w` of the track).
    pub name: String,
    /// Lower end (the same expression as `upper` when fixed).
    pub lower: CExpr,
    /// Upper end.
    pub upper: CExpr,
    /// Fixed (`name = e`) rather than bounded.
    pub fixed: bool,
    /// Source.
    pub span: Span,
}

/// One weighted objective term.
#[derive(Clone, Debug, PartialEq)]
pub enum Objective {
    /// weight * T
    FinalTime(f64),
    /// weight * integral of an expression of the model.
    Integral(f64, CExpr),
    /// weight * sum_k h ((u_{k+1} - u_k)/h)^2 for control index.
    Rate(f64, usize),
    /// weight * an expression at the final time.
    Terminal(f64, CExpr),
}

/// The final time.
#[derive(Clone, Debug, PartialEq)]
pub enum FinalTime {
    /// Free.
    Free,
    /// Fixed (s).
    Fixed(f64),
    /// Bounded (s).
    Range(f64, f64),
}

/// Where an initial guess comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Guess {
    /// States from `start`, position along the centre line at this speed (m/s), if given.
    Centerline(Option<f64>),
    /// A previous solution file.
    File(String),
    /// The solution of another problem of the program.
    From(String),
}

/// A checked problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Name.
    pub name: String,
    /// Description.
    pub doc: Option<String>,
    /// Index of the model in `Program::models`.
    pub model: usize,
    /// Track and the model's position variables (X, Y) bound to it.
    pub track: Option<(usize, String, String)>,
    /// Parameter overrides: model parameter index and value (an expression of the parameters).
    pub set: Vec<(usize, CExpr)>,
    /// Controls held fixed: control index and its value as an expression of `time`.
    pub fixed: Vec<(usize, CExpr)>,
    /// Initial conditions.
    pub initial: Vec<Bound>,
    /// Final conditions.
    pub final_: Vec<Bound>,
    /// Bounds over the whole horizon.
    pub bounds: Vec<Bound>,
    /// Parameters freed as decision variables (`optimize p in [lo, hi]`):
    /// the parameter's name and its range, in order.
    pub optimize: Vec<Bound>,
    /// Objective terms (empty: a simulation).
    pub objective: Vec<Objective>,
    /// Final time.
    pub time: FinalTime,
    /// Number of intervals.
    pub intervals: usize,
    /// Coarser grids solved first.
    pub intervals_after: Vec<usize>,
    /// Collocation scheme.
    pub scheme: String,
    /// Controls `constant` or `linear` over an interval.
    pub controls: String,
    /// Initial guess.
    pub guess: Guess,
    /// The quasi-steady speed profile of a centre-line guess: lateral,
    /// longitudinal and braking accelerations (m/s^2); `speed` is its top speed.
    pub guess_profile: Option<[f64; 3]>,
    /// The independent variable: time, or the arc length along the track.
    pub independent: Independent,
    /// Periodic states (`periodic;`): `Some(empty)` for every state but the
    /// time, `Some(names)` for those, `None` when not periodic.
    pub periodic: Option<Vec<String>>,
    /// How the spatial formulation's intervals are laid along the track
    /// (`mesh ...;`); `None`: the default of the track's kind
    /// ([`MeshRule::default_for`]).
    pub mesh: Option<MeshRule>,
    /// Source.
    pub span: Span,
}

/// How the intervals of a problem in the spatial formulation are laid
/// along its track. On a track of pieces each piece takes a share of the
/// intervals (at least one, with a node on every join) and divides it
/// equally; a centre line from a CSV file is one piece.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MeshRule {
    /// `mesh uniform;`: shares in proportion to the pieces' lengths, so
    /// that a curve's intervals are all of one length.
    Uniform,
    /// `mesh turning L;`: every interval has the same length plus `L` (m)
    /// times the angle it turns through (rad), so that the bends, where
    /// the car's state changes fastest, get shorter intervals than the
    /// straights; on pieces, the shares in proportion to that measure.
    Turning(f64),
}

impl MeshRule {
    /// The rule of a problem that states none: [`MeshRule::Turning`] of
    /// [`vdm_track::DEFAULT_TURNING_LENGTH`] on a track from a CSV file,
    /// [`MeshRule::Uniform`] on a track of pieces (whose joins already
    /// carry nodes, and whose reference problems are the thesis's).
    pub fn default_for(csv: bool) -> MeshRule {
        if csv {
            MeshRule::Turning(vdm_track::DEFAULT_TURNING_LENGTH)
        } else {
            MeshRule::Uniform
        }
    }
}

/// A problem's independent variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Independent {
    /// Time (the model as written).
    Time,
    /// The arc length `s` along the problem's track (the spatial formulation).
    Space,
}

/// Everything a set of files declares, checked.
#[derive(Clone, Debug)]
pub struct Program {
    /// The sources, for messages.
    pub sources: SourceMap,
    /// Every parameter declared at top level or in a group.
    pub params: Vec<Param>,
    /// User functions.
    pub functions: Vec<Function>,
    /// Models.
    pub models: Vec<Model>,
    /// Tracks.
    pub tracks: Vec<Track>,
    /// Problems.
    pub problems: Vec<Problem>,
}

impl Program {
    /// The model of a name.
    pub fn model(&self, name: &str) -> Option<&Model> {
        self.models.iter().find(|m| m.name == name)
    }

    /// The problem of a name.
    pub fn problem(&self, name: &str) -> Option<&Problem> {
        self.problems.iter().find(|p| p.name == name)
    }
}

/// Schemes the runtime implements.
pub const SCHEMES: &str = "midpoint, trapezoidal, hermite_simpson, radau3";

/// How many times the mean spacing of a CSV track's points an interval may
/// be before `vdm check` warns that the grid does not see the track
/// (`Diagnostic::CoarseMesh`).
pub const COARSE_MESH_FACTOR: f64 = 10.0;

/// The mean interval length and the mean spacing of the track file's
/// points (m) when `intervals` intervals over `horizon` m are more than
/// [`COARSE_MESH_FACTOR`] times the spacing of `points` points along a
/// track `track_length` m long: the rule of `vdm check`'s `coarse-mesh`
/// warning, and of `vdm solve --nodes`'s.
pub fn coarse_mesh(
    horizon: f64,
    intervals: usize,
    track_length: f64,
    points: usize,
) -> Option<(f64, f64)> {
    let spacing = track_length / points.max(1) as f64;
    let length = horizon / intervals.max(1) as f64;
    (length > COARSE_MESH_FACTOR * spacing).then_some((length, spacing))
}

/// An arc length in metres for a message: rounded to the millimetre,
/// without trailing zeros (`-50`, `627.624`).
pub fn metres(x: f64) -> String {
    format!("{}", (x * 1000.0).round() / 1000.0)
}

/// The number of laps of a closed track of length `lap` in a horizon of
/// length `len`, if it is a whole number (to 1e-9 of a lap); otherwise the
/// fractional number of laps.
pub fn whole_laps(len: f64, lap: f64) -> Result<u64, f64> {
    let laps = len / lap;
    let k = laps.round();
    if k >= 1.0 && (laps - k).abs() <= 1e-9 {
        Ok(k as u64)
    } else {
        Err(laps)
    }
}

/// Why a periodic problem's horizon of `len` on a lap of `lap` (`laps`
/// laps of it) is refused.
pub fn periodic_horizon_message(len: f64, lap: f64, laps: f64) -> String {
    format!(
        "`periodic` on a horizon of {} m, {laps:.4} laps of the track ({} m): a periodic condition makes the state at the end equal to the state at the start, which holds on a whole number of laps only (drop `initial s`/`final s` for one lap from s = 0)",
        metres(len),
        metres(lap)
    )
}
