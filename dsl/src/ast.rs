//! The syntax tree of a `.vdm` file, as written: names are strings, nothing is
//! resolved or checked. Every node carries its [`Span`].
//!
//! Produced by `parse`, consumed by `check`; this module holds only data and
//! small accessors.

use crate::source::Span;

/// A name with its position.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The text.
    pub name: String,
    /// Where it is written.
    pub span: Span,
}

/// One parsed file.
#[derive(Clone, Debug, PartialEq)]
pub struct Module {
    /// The items, in source order.
    pub items: Vec<Item>,
}

/// A top-level item.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// `import "file.vdm";`
    Import(Import),
    /// `group name { ... }`
    Group(Group),
    /// `constant ...;`
    Constant(ConstDecl),
    /// `parameter ...;`
    Parameter(ParamDecl),
    /// `function ...`
    Function(Function),
    /// `model ...`
    Model(Model),
    /// `track ...`
    Track(Track),
    /// `problem ...`
    Problem(Problem),
}

/// `import "path";`
#[derive(Clone, Debug, PartialEq)]
pub struct Import {
    /// The path, relative to the importing file.
    pub path: String,
    /// The whole statement.
    pub span: Span,
}

/// `group name { parameter ...; constant ...; }`
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// The group name, the first part of its parameters' keys.
    pub name: Ident,
    /// Its parameters.
    pub parameters: Vec<ParamDecl>,
    /// Its constants.
    pub constants: Vec<ConstDecl>,
    /// Doc comment.
    pub doc: Option<String>,
}

/// A unit as written, with its tree.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitExpr {
    /// The tree.
    pub node: UnitNode,
    /// Where it is written.
    pub span: Span,
}

/// The tree of a written unit.
#[derive(Clone, Debug, PartialEq)]
pub enum UnitNode {
    /// The pure number `1`.
    One,
    /// A unit name such as `m` or `N`.
    Name(Ident),
    /// `a * b`
    Mul(Box<UnitExpr>, Box<UnitExpr>),
    /// `a / b`
    Div(Box<UnitExpr>, Box<UnitExpr>),
    /// `a ^ (num/den)`
    Pow(Box<UnitExpr>, i32, i32),
}

/// `constant name [: unit] = value;`
#[derive(Clone, Debug, PartialEq)]
pub struct ConstDecl {
    /// Name.
    pub name: Ident,
    /// Declared unit, if any.
    pub unit: Option<UnitExpr>,
    /// Value (a constant expression).
    pub value: Expr,
    /// Doc comment or description string.
    pub doc: Option<String>,
}

/// `parameter name: unit = default (attrs) "text";`
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    /// Name.
    pub name: Ident,
    /// Unit.
    pub unit: UnitExpr,
    /// Default value (a constant expression).
    pub value: Expr,
    /// Attributes (`min`, `max`).
    pub attrs: Vec<Attr>,
    /// Doc comment or description string.
    pub doc: Option<String>,
    /// The group it was declared in, if any.
    pub group: Option<String>,
}

/// `key = value` inside `( )`.
#[derive(Clone, Debug, PartialEq)]
pub struct Attr {
    /// The key.
    pub key: Ident,
    /// The value.
    pub value: Expr,
}

/// `function name(args) -> unit = body;`
#[derive(Clone, Debug, PartialEq)]
pub struct Function {
    /// Name.
    pub name: Ident,
    /// Typed arguments.
    pub params: Vec<(Ident, UnitExpr)>,
    /// Unit of the result.
    pub ret: UnitExpr,
    /// Local definitions, in order.
    pub lets: Vec<LetDecl>,
    /// The result.
    pub body: Expr,
    /// Doc comment.
    pub doc: Option<String>,
    /// The whole function.
    pub span: Span,
}

/// `model name [extends base] { ... }`
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Name.
    pub name: Ident,
    /// The model it derives from.
    pub extends: Option<Ident>,
    /// Body, in source order.
    pub items: Vec<ModelItem>,
    /// Doc comment.
    pub doc: Option<String>,
    /// The whole model.
    pub span: Span,
}

/// One declaration in a model body.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelItem {
    /// `override` keyword, if written.
    pub override_span: Option<Span>,
    /// The declaration.
    pub kind: ModelItemKind,
    /// The whole item.
    pub span: Span,
}

/// The kinds of model declarations.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelItemKind {
    /// `state`, `algebraic` or `control`.
    Var(VarDecl),
    /// A model-local parameter.
    Parameter(ParamDecl),
    /// A model-local constant.
    Constant(ConstDecl),
    /// `let`.
    Let(LetDecl),
    /// `output`.
    Output(OutputDecl),
    /// `equation`.
    Equation(Equation),
    /// `constraint`.
    Constraint(Constraint),
}

impl ModelItemKind {
    /// The name the item declares (equations and constraints: their label).
    pub fn name(&self) -> Option<&Ident> {
        match self {
            ModelItemKind::Var(v) => Some(&v.name),
            ModelItemKind::Parameter(p) => Some(&p.name),
            ModelItemKind::Constant(c) => Some(&c.name),
            ModelItemKind::Let(l) => Some(&l.name),
            ModelItemKind::Output(o) => Some(&o.name),
            ModelItemKind::Equation(e) => e.label.as_ref(),
            ModelItemKind::Constraint(c) => c.label.as_ref(),
        }
    }

    /// A word for the kind, for messages.
    pub fn describe(&self) -> &'static str {
        match self {
            ModelItemKind::Var(v) => v.kind.word(),
            ModelItemKind::Parameter(_) => "parameter",
            ModelItemKind::Constant(_) => "constant",
            ModelItemKind::Let(_) => "let",
            ModelItemKind::Output(_) => "output",
            ModelItemKind::Equation(_) => "equation",
            ModelItemKind::Constraint(_) => "constraint",
        }
    }
}

/// The kind of an unknown.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarKind {
    /// Differential state.
    State,
    /// Algebraic unknown.
    Algebraic,
    /// Control input.
    Control,
}

impl VarKind {
    /// The keyword.
    pub fn word(self) -> &'static str {
        match self {
            VarKind::State => "state",
            VarKind::Algebraic => "algebraic",
            VarKind::Control => "control",
        }
    }
}

/// `state|algebraic|control name: unit (attrs) "text";`
#[derive(Clone, Debug, PartialEq)]
pub struct VarDecl {
    /// Kind.
    pub kind: VarKind,
    /// Name.
    pub name: Ident,
    /// Unit.
    pub unit: UnitExpr,
    /// `min`, `max`, `start`, `nominal`.
    pub attrs: Vec<Attr>,
    /// Doc comment or description.
    pub doc: Option<String>,
}

/// `let name [: unit] = value;`
#[derive(Clone, Debug, PartialEq)]
pub struct LetDecl {
    /// Name.
    pub name: Ident,
    /// Declared unit, if any.
    pub unit: Option<UnitExpr>,
    /// Definition.
    pub value: Expr,
    /// Doc comment.
    pub doc: Option<String>,
}

/// `output name [: unit] = value;`
#[derive(Clone, Debug, PartialEq)]
pub struct OutputDecl {
    /// Name.
    pub name: Ident,
    /// Declared unit, if any.
    pub unit: Option<UnitExpr>,
    /// Definition.
    pub value: Expr,
    /// Doc comment or description.
    pub doc: Option<String>,
}

/// `equation [label:] lhs = rhs;`
#[derive(Clone, Debug, PartialEq)]
pub struct Equation {
    /// Label.
    pub label: Option<Ident>,
    /// Left side.
    pub lhs: Expr,
    /// Right side.
    pub rhs: Expr,
    /// The whole equation.
    pub span: Span,
    /// Doc comment.
    pub doc: Option<String>,
}

/// A relation of a constraint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RelOp {
    /// `<=`
    Le,
    /// `>=`
    Ge,
    /// `==`
    Eq,
}

impl RelOp {
    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        match self {
            RelOp::Le => "<=",
            RelOp::Ge => ">=",
            RelOp::Eq => "==",
        }
    }
}

/// `constraint [label:] a op b [op c];`
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// Label.
    pub label: Option<Ident>,
    /// Two or three sides.
    pub sides: Vec<Expr>,
    /// One or two relations, with their spans.
    pub ops: Vec<(RelOp, Span)>,
    /// The whole constraint.
    pub span: Span,
    /// Doc comment.
    pub doc: Option<String>,
}

/// `track name { ... }`
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Name.
    pub name: Ident,
    /// Statements in order.
    pub items: Vec<TrackItem>,
    /// Doc comment.
    pub doc: Option<String>,
    /// The whole track.
    pub span: Span,
}

/// A direction of turning.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Turn {
    /// Counter-clockwise.
    Left,
    /// Clockwise.
    Right,
}

/// One statement of a track, with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackItem {
    /// The statement.
    pub kind: TrackItemKind,
    /// Where it is written.
    pub span: Span,
}

/// The statements of a track.
#[derive(Clone, Debug, PartialEq)]
pub enum TrackItemKind {
    /// `start (x, y) heading a;`
    Start {
        /// X of the start.
        x: Expr,
        /// Y of the start.
        y: Expr,
        /// Heading of the start.
        heading: Expr,
    },
    /// `width w;`
    Width(Expr),
    /// `margin m;`
    Margin(Expr),
    /// `straight l;`
    Straight(Expr),
    /// `arc left|right radius angle;`
    Arc {
        /// Direction.
        turn: Turn,
        /// Centre-line radius.
        radius: Expr,
        /// Angle swept.
        angle: Expr,
    },
    /// `csv "file" [open];`
    Csv {
        /// The path as written (relative to the file of the track).
        path: String,
        /// `open`: an open piece rather than a closed circuit.
        open: bool,
    },
    /// `smoothing d;` (the smoothing tolerance of a `csv` centre line).
    Smoothing(Expr),
    /// `crossings n;` (how many times a `csv` centre line crosses itself).
    Crossings(Expr),
}

/// `problem name { ... }`
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Name.
    pub name: Ident,
    /// The problem it starts from.
    pub extends: Option<Ident>,
    /// Statements in order.
    pub items: Vec<ProblemItem>,
    /// Doc comment.
    pub doc: Option<String>,
    /// The whole problem.
    pub span: Span,
}

/// One statement of a problem, with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct ProblemItem {
    /// The statement.
    pub kind: ProblemItemKind,
    /// Where it is written.
    pub span: Span,
}

/// The statements of a problem.
#[derive(Clone, Debug, PartialEq)]
pub enum ProblemItemKind {
    /// `model name;`
    Model(Ident),
    /// `track name [on (X, Y)];`
    Track {
        /// The track.
        name: Ident,
        /// The model's position variables, if not `X`, `Y`.
        on: Option<(Ident, Ident)>,
    },
    /// `set parameter = value;`
    Set(Ident, Expr),
    /// `fix control = value;`
    Fix(Ident, Expr),
    /// `initial condition;`
    Initial(Condition),
    /// `final condition;`
    Final(Condition),
    /// `bound name in [lo, hi];`
    Bound(Ident, Expr, Expr),
    /// `minimize objective;`
    Minimize(Vec<ObjTerm>),
    /// `time ...;`
    Time(TimeSpec),
    /// `intervals N [after ...];`
    Intervals {
        /// Final number of intervals.
        n: u64,
        /// Coarser grids solved first.
        after: Vec<u64>,
    },
    /// `intervals every L [after L1, L2, ...];` (spatial problems)
    IntervalsEvery {
        /// The longest interval of the final grid (a length).
        every: Expr,
        /// The longest intervals of the coarser grids solved first.
        after: Vec<Expr>,
    },
    /// `scheme name;`
    Scheme(Ident),
    /// `controls constant|linear;`
    Controls(Ident),
    /// `mesh uniform;` or `mesh turning L;`: the rule and its length.
    Mesh(Ident, Option<Expr>),
    /// `guess ...;`
    Guess(Guess),
    /// `independent s;` or `independent time;`
    Independent(Ident),
    /// `periodic [names];` (empty: every state but the time)
    Periodic(Vec<Ident>),
    /// `optimize parameter in [lo, hi];`
    Optimize(Ident, Expr, Expr),
}

/// A boundary condition.
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// The variable.
    pub name: Ident,
    /// Fixed or bounded.
    pub value: CondValue,
}

/// Fixed or bounded.
#[derive(Clone, Debug, PartialEq)]
pub enum CondValue {
    /// `= e`
    Fixed(Expr),
    /// `in [lo, hi]`
    Range(Expr, Expr),
}

/// The final time.
#[derive(Clone, Debug, PartialEq)]
pub enum TimeSpec {
    /// `time free;`
    Free,
    /// `time = T;`
    Fixed(Expr),
    /// `time in [lo, hi];`
    Range(Expr, Expr),
}

/// One weighted objective term.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjTerm {
    /// `+1` or `-1`.
    pub sign: f64,
    /// The weight, if written.
    pub weight: Option<Expr>,
    /// The term.
    pub atom: ObjAtom,
    /// The whole term.
    pub span: Span,
}

/// Objective building blocks.
#[derive(Clone, Debug, PartialEq)]
pub enum ObjAtom {
    /// `final_time`
    FinalTime,
    /// `integral(e)`
    Integral(Expr),
    /// `rate(u)`
    Rate(Ident),
    /// `terminal(e)`
    Terminal(Expr),
}

/// Where the initial guess comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Guess {
    /// `centerline (speed = e)`
    Centerline(Vec<Attr>),
    /// `file "x.json"`
    File(String, Span),
    /// `from problem`
    From(Ident),
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// The node.
    pub kind: ExprKind,
    /// Where it is written.
    pub span: Span,
}

/// Unary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnOp {
    /// `-`
    Neg,
    /// `not`
    Not,
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^`
    Pow,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `==`
    Eq,
    /// `!=`
    Ne,
    /// `and`
    And,
    /// `or`
    Or,
}

impl BinOp {
    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Pow => "^",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::Eq => "==",
            BinOp::Ne => "!=",
            BinOp::And => "and",
            BinOp::Or => "or",
        }
    }

    /// True for comparisons.
    pub fn is_comparison(self) -> bool {
        matches!(
            self,
            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne
        )
    }
}

/// Expression nodes.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number with an optional unit.
    Number {
        /// The value as written (before unit scaling).
        value: f64,
        /// The unit, if written.
        unit: Option<UnitExpr>,
    },
    /// A name.
    Name(String),
    /// `der(x)`
    Der(Ident),
    /// `f(args)`
    Call {
        /// The function.
        func: Ident,
        /// Its arguments.
        args: Vec<Expr>,
    },
    /// `-a`, `not a`
    Unary(UnOp, Box<Expr>),
    /// `a op b`
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `if c then a else b`
    If(Box<Expr>, Box<Expr>, Box<Expr>),
}
