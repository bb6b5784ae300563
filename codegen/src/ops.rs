//! The operators of the expression DAG and their numeric meaning.
//!
//! This is the single definition of what every operator computes: constant
//! folding ([`crate::simplify`]), the interpreter ([`crate::tape`]) and the
//! emitted Rust ([`crate::emit`], which writes the same formulas) all follow it.
//! Booleans are `f64`: comparisons give `1.0` or `0.0`, and a condition is true
//! iff it is not `0.0` (so `NaN` counts as true).

/// Operators with one operand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum UnaryOp {
    /// `-x`.
    Neg,
    /// `sin(x)`.
    Sin,
    /// `cos(x)`.
    Cos,
    /// `tan(x)`.
    Tan,
    /// `atan(x)`.
    Atan,
    /// `exp(x)`.
    Exp,
    /// Natural logarithm `log(x)`.
    Log,
    /// `sqrt(x)`.
    Sqrt,
    /// `tanh(x)`.
    Tanh,
    /// `abs(x)`.
    Abs,
    /// Logical not: `1` if `x == 0`, else `0`.
    Not,
}

/// Operators with two operands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BinaryOp {
    /// `a + b`.
    Add,
    /// `a - b`.
    Sub,
    /// `a * b`.
    Mul,
    /// `a / b`.
    Div,
    /// `a ^ b` with a general exponent (`f64::powf`).
    Pow,
    /// `atan2(a, b)` (`a` is y, `b` is x).
    Atan2,
    /// `min(a, b)` (`f64::min`).
    Min,
    /// `max(a, b)` (`f64::max`).
    Max,
    /// `a < b`.
    Lt,
    /// `a <= b`.
    Le,
    /// `a > b`.
    Gt,
    /// `a >= b`.
    Ge,
    /// `a == b`.
    Eq,
    /// `a != b`.
    Ne,
    /// Logical and of two conditions.
    And,
    /// Logical or of two conditions.
    Or,
}

/// Operators with three operands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TernaryOp {
    /// Smooth minimum `smin(a, b, eps) = (a + b - sqrt((a - b)^2 + eps^2)) / 2`.
    Smin,
    /// Smooth maximum `smax(a, b, eps) = (a + b + sqrt((a - b)^2 + eps^2)) / 2`.
    Smax,
    /// `if a then b else c` (`a` true iff not `0`).
    If,
}

fn truth(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

impl UnaryOp {
    /// The value of the operator at `x`.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            UnaryOp::Neg => -x,
            UnaryOp::Sin => x.sin(),
            UnaryOp::Cos => x.cos(),
            UnaryOp::Tan => x.tan(),
            UnaryOp::Atan => x.atan(),
            UnaryOp::Exp => x.exp(),
            UnaryOp::Log => x.ln(),
            UnaryOp::Sqrt => x.sqrt(),
            UnaryOp::Tanh => x.tanh(),
            UnaryOp::Abs => x.abs(),
            UnaryOp::Not => truth(x == 0.0),
        }
    }

    /// The name of the operator as a function (`"-"` for negation, `"not"` for not).
    pub fn name(self) -> &'static str {
        match self {
            UnaryOp::Neg => "-",
            UnaryOp::Sin => "sin",
            UnaryOp::Cos => "cos",
            UnaryOp::Tan => "tan",
            UnaryOp::Atan => "atan",
            UnaryOp::Exp => "exp",
            UnaryOp::Log => "log",
            UnaryOp::Sqrt => "sqrt",
            UnaryOp::Tanh => "tanh",
            UnaryOp::Abs => "abs",
            UnaryOp::Not => "not",
        }
    }
}

impl BinaryOp {
    /// The value of the operator at `(a, b)`.
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            BinaryOp::Add => a + b,
            BinaryOp::Sub => a - b,
            BinaryOp::Mul => a * b,
            BinaryOp::Div => a / b,
            BinaryOp::Pow => a.powf(b),
            BinaryOp::Atan2 => a.atan2(b),
            BinaryOp::Min => a.min(b),
            BinaryOp::Max => a.max(b),
            BinaryOp::Lt => truth(a < b),
            BinaryOp::Le => truth(a <= b),
            BinaryOp::Gt => truth(a > b),
            BinaryOp::Ge => truth(a >= b),
            BinaryOp::Eq => truth(a == b),
            BinaryOp::Ne => truth(a != b),
            BinaryOp::And => truth(a != 0.0 && b != 0.0),
            BinaryOp::Or => truth(a != 0.0 || b != 0.0),
        }
    }

    /// Whether `op(a, b) == op(b, a)` exactly, for all `a`, `b` (IEEE `+`, `*`, `min`, `max` are).
    pub fn is_commutative(self) -> bool {
        matches!(
            self,
            BinaryOp::Add
                | BinaryOp::Mul
                | BinaryOp::Eq
                | BinaryOp::Ne
                | BinaryOp::And
                | BinaryOp::Or
        )
    }

    /// Whether the result is always `0` or `1` (comparisons and logical operators).
    pub fn is_boolean(self) -> bool {
        matches!(
            self,
            BinaryOp::Lt
                | BinaryOp::Le
                | BinaryOp::Gt
                | BinaryOp::Ge
                | BinaryOp::Eq
                | BinaryOp::Ne
                | BinaryOp::And
                | BinaryOp::Or
        )
    }

    /// The infix symbol (`"+"`, `"<="`, `"and"`, ...) or the function name (`"atan2"`, `"min"`, `"max"`).
    pub fn symbol(self) -> &'static str {
        match self {
            BinaryOp::Add => "+",
            BinaryOp::Sub => "-",
            BinaryOp::Mul => "*",
            BinaryOp::Div => "/",
            BinaryOp::Pow => "^",
            BinaryOp::Atan2 => "atan2",
            BinaryOp::Min => "min",
            BinaryOp::Max => "max",
            BinaryOp::Lt => "<",
            BinaryOp::Le => "<=",
            BinaryOp::Gt => ">",
            BinaryOp::Ge => ">=",
            BinaryOp::Eq => "==",
            BinaryOp::Ne => "!=",
            BinaryOp::And => "and",
            BinaryOp::Or => "or",
        }
    }
}

impl TernaryOp {
    /// The value of the operator at `(a, b, c)`.
    pub fn apply(self, a: f64, b: f64, c: f64) -> f64 {
        match self {
            TernaryOp::Smin => smin(a, b, c),
            TernaryOp::Smax => smax(a, b, c),
            TernaryOp::If => {
                if a != 0.0 {
                    b
                } else {
                    c
                }
            }
        }
    }

    /// The function name (`"smin"`, `"smax"`, `"if"`).
    pub fn name(self) -> &'static str {
        match self {
            TernaryOp::Smin => "smin",
            TernaryOp::Smax => "smax",
            TernaryOp::If => "if",
        }
    }
}

/// Smooth minimum, computed as `(a + b - sqrt(d*d + eps*eps)) * 0.5` with `d = a - b`.
pub fn smin(a: f64, b: f64, eps: f64) -> f64 {
    let d = a - b;
    (a + b - (d * d + eps * eps).sqrt()) * 0.5
}

/// Smooth maximum, computed as `(a + b + sqrt(d*d + eps*eps)) * 0.5` with `d = a - b`.
pub fn smax(a: f64, b: f64, eps: f64) -> f64 {
    let d = a - b;
    (a + b + (d * d + eps * eps).sqrt()) * 0.5
}

/// Integer power, computed as products for `n` in `-1..=4` and `f64::powi` otherwise
/// (the emitted code writes the same products).
pub fn powi(x: f64, n: i32) -> f64 {
    match n {
        0 => 1.0,
        1 => x,
        2 => x * x,
        3 => x * x * x,
        4 => {
            let x2 = x * x;
            x2 * x2
        }
        -1 => 1.0 / x,
        _ => x.powi(n),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn semantics() {
        assert_eq!(UnaryOp::Not.apply(0.0), 1.0);
        assert_eq!(UnaryOp::Not.apply(f64::NAN), 0.0);
        assert_eq!(BinaryOp::Le.apply(1.0, 1.0), 1.0);
        assert_eq!(BinaryOp::And.apply(2.0, 0.0), 0.0);
        assert_eq!(BinaryOp::Or.apply(2.0, 0.0), 1.0);
        assert_eq!(TernaryOp::If.apply(0.0, 1.0, 2.0), 2.0);
        assert_eq!(TernaryOp::If.apply(f64::NAN, 1.0, 2.0), 1.0);
        assert!((smin(1.0, 3.0, 1e-9) - 1.0).abs() < 1e-12);
        assert!((smax(1.0, 3.0, 1e-9) - 3.0).abs() < 1e-12);
        assert_eq!(smin(2.0, 2.0, 2.0), 1.0);
        for n in -3..7 {
            let x: f64 = 1.3;
            assert!((powi(x, n) - x.powi(n)).abs() < 1e-14 * x.powi(n).abs().max(1.0));
        }
    }
}
