//! Physical units: dimensions with rational exponents over the SI base units,
//! a scale factor to SI, parsing of written units and their display.
//!
//! `rad` is dimensionless (as physics treats it), so `rad/s` and `1/s` are the
//! same unit. This module is pure arithmetic; it reports nothing itself.

use std::fmt;

use crate::ast::{UnitExpr, UnitNode};

/// A small exact fraction, always normalised (positive denominator, lowest terms).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Ratio {
    /// Numerator.
    pub num: i32,
    /// Denominator, > 0.
    pub den: i32,
}

fn gcd(a: i32, b: i32) -> i32 {
    let (mut a, mut b) = (a.abs(), b.abs());
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a.max(1)
}

impl Ratio {
    /// `num / den`, normalised; `den` must not be 0 (0 is treated as 1).
    pub fn new(num: i32, den: i32) -> Ratio {
        let den = if den == 0 { 1 } else { den };
        let s = if den < 0 { -1 } else { 1 };
        let g = gcd(num, den);
        Ratio {
            num: s * num / g,
            den: s * den / g,
        }
    }

    /// The integer `n`.
    pub fn int(n: i32) -> Ratio {
        Ratio { num: n, den: 1 }
    }

    /// Zero?
    pub fn is_zero(self) -> bool {
        self.num == 0
    }

    fn add(self, o: Ratio) -> Ratio {
        Ratio::new(
            self.num
                .saturating_mul(o.den)
                .saturating_add(o.num.saturating_mul(self.den)),
            self.den.saturating_mul(o.den),
        )
    }

    fn mul(self, o: Ratio) -> Ratio {
        Ratio::new(
            self.num.saturating_mul(o.num),
            self.den.saturating_mul(o.den),
        )
    }

    /// The closest fraction with a small denominator to a float, if close enough.
    pub fn from_f64(x: f64) -> Option<Ratio> {
        if !x.is_finite() || x.abs() > 1000.0 {
            return None;
        }
        for den in 1..=12 {
            let n = x * den as f64;
            if (n - n.round()).abs() < 1e-9 {
                return Some(Ratio::new(n.round() as i32, den));
            }
        }
        None
    }
}

impl fmt::Display for Ratio {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "({}/{})", self.num, self.den)
        }
    }
}

/// Names of the base dimensions, in [`Dim`] order.
pub const BASE: [&str; 7] = ["kg", "m", "s", "A", "K", "mol", "cd"];

/// A dimension: the exponents of the seven SI base units.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dim(pub [Ratio; 7]);

impl Dim {
    /// The dimensionless unit.
    pub const ONE: Dim = Dim([Ratio { num: 0, den: 1 }; 7]);

    /// A dimension from integer exponents (kg, m, s, A, K).
    pub fn of(kg: i32, m: i32, s: i32, a: i32, k: i32) -> Dim {
        let mut d = Dim::ONE;
        d.0[0] = Ratio::int(kg);
        d.0[1] = Ratio::int(m);
        d.0[2] = Ratio::int(s);
        d.0[3] = Ratio::int(a);
        d.0[4] = Ratio::int(k);
        d
    }

    /// Dimensionless?
    pub fn is_one(&self) -> bool {
        self.0.iter().all(|r| r.is_zero())
    }

    /// Product.
    pub fn mul(&self, o: &Dim) -> Dim {
        let mut d = *self;
        for (a, b) in d.0.iter_mut().zip(o.0.iter()) {
            *a = a.add(*b);
        }
        d
    }

    /// Quotient.
    pub fn div(&self, o: &Dim) -> Dim {
        self.mul(&o.pow(Ratio::int(-1)))
    }

    /// Power.
    pub fn pow(&self, p: Ratio) -> Dim {
        let mut d = *self;
        for a in d.0.iter_mut() {
            *a = a.mul(p);
        }
        d
    }
}

/// Derived units recognised when a dimension is displayed.
const DERIVED: &[(&str, [i32; 5])] = &[
    ("N*m", [1, 2, -2, 0, 0]),
    ("N*m/s", [1, 2, -3, 0, 0]),
    ("N", [1, 1, -2, 0, 0]),
    ("N/m", [1, 0, -2, 0, 0]),
    ("N*s", [1, 1, -1, 0, 0]),
    ("Pa", [1, -1, -2, 0, 0]),
    ("kg*m^2", [1, 2, 0, 0, 0]),
    ("m/s", [0, 1, -1, 0, 0]),
    ("m/s^2", [0, 1, -2, 0, 0]),
    ("1/s", [0, 0, -1, 0, 0]),
    ("1/s^2", [0, 0, -2, 0, 0]),
    ("kg/m^3", [1, -3, 0, 0, 0]),
    ("m^2", [0, 2, 0, 0, 0]),
    ("m^2/s^2", [0, 2, -2, 0, 0]),
    ("1/N", [-1, -1, 2, 0, 0]),
    ("1/m", [0, -1, 0, 0, 0]),
];

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_one() {
            return write!(f, "1");
        }
        for (name, e) in DERIVED {
            if *self == Dim::of(e[0], e[1], e[2], e[3], e[4]) {
                return write!(f, "{name}");
            }
        }
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (i, r) in self.0.iter().enumerate() {
            if r.is_zero() {
                continue;
            }
            let positive = r.num > 0;
            let a = Ratio::new(r.num.abs(), r.den);
            let s = if a == Ratio::int(1) {
                BASE[i].to_string()
            } else {
                format!("{}^{}", BASE[i], a)
            };
            if positive {
                num.push(s)
            } else {
                den.push(s)
            }
        }
        let n = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("*")
        };
        if den.is_empty() {
            write!(f, "{n}")
        } else if den.len() == 1 {
            write!(f, "{n}/{}", den[0])
        } else {
            write!(f, "{n}/({})", den.join("*"))
        }
    }
}

/// A unit: a dimension and the factor that converts a value in it to SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// The dimension.
    pub dim: Dim,
    /// Value in SI = value in this unit * scale.
    pub scale: f64,
}

impl Unit {
    /// A coherent SI unit of a dimension.
    pub fn si(dim: Dim) -> Unit {
        Unit { dim, scale: 1.0 }
    }
}

/// A named unit of the vocabulary.
fn named(name: &str) -> Option<Unit> {
    use std::f64::consts::PI;
    let (d, scale) = match name {
        "kg" => (Dim::of(1, 0, 0, 0, 0), 1.0),
        "g" => (Dim::of(1, 0, 0, 0, 0), 1e-3),
        "m" => (Dim::of(0, 1, 0, 0, 0), 1.0),
        "km" => (Dim::of(0, 1, 0, 0, 0), 1e3),
        "cm" => (Dim::of(0, 1, 0, 0, 0), 1e-2),
        "mm" => (Dim::of(0, 1, 0, 0, 0), 1e-3),
        "s" => (Dim::of(0, 0, 1, 0, 0), 1.0),
        "h" => (Dim::of(0, 0, 1, 0, 0), 3600.0),
        "A" => (Dim::of(0, 0, 0, 1, 0), 1.0),
        "K" => (Dim::of(0, 0, 0, 0, 1), 1.0),
        "N" => (Dim::of(1, 1, -2, 0, 0), 1.0),
        "J" => (Dim::of(1, 2, -2, 0, 0), 1.0),
        "W" => (Dim::of(1, 2, -3, 0, 0), 1.0),
        "kW" => (Dim::of(1, 2, -3, 0, 0), 1e3),
        "Pa" => (Dim::of(1, -1, -2, 0, 0), 1.0),
        "V" => (Dim::of(1, 2, -3, -1, 0), 1.0),
        "Hz" => (Dim::of(0, 0, -1, 0, 0), 1.0),
        "rad" => (Dim::ONE, 1.0),
        "deg" => (Dim::ONE, PI / 180.0),
        "rpm" => (Dim::of(0, 0, -1, 0, 0), 2.0 * PI / 60.0),
        _ => return None,
    };
    Some(Unit { dim: d, scale })
}

/// Every unit name the language knows, for messages.
pub const KNOWN_UNITS: &str = "kg g m km cm mm s h A K N J W kW Pa V Hz rad deg rpm";

/// Evaluates a written unit; on an unknown name returns that name's identifier.
pub fn eval(u: &UnitExpr) -> Result<Unit, &crate::ast::Ident> {
    Ok(match &u.node {
        UnitNode::One => Unit::si(Dim::ONE),
        UnitNode::Name(id) => named(&id.name).ok_or(id)?,
        UnitNode::Mul(a, b) => {
            let (a, b) = (eval(a)?, eval(b)?);
            Unit {
                dim: a.dim.mul(&b.dim),
                scale: a.scale * b.scale,
            }
        }
        UnitNode::Div(a, b) => {
            let (a, b) = (eval(a)?, eval(b)?);
            Unit {
                dim: a.dim.div(&b.dim),
                scale: a.scale / b.scale,
            }
        }
        UnitNode::Pow(a, n, d) => {
            let a = eval(a)?;
            Unit {
                dim: a.dim.pow(Ratio::new(*n, *d)),
                scale: a.scale.powf(*n as f64 / *d as f64),
            }
        }
    })
}

/// Writes a unit tree back as text (`N*m/rad`).
pub fn text(u: &UnitExpr) -> String {
    fn go(u: &UnitExpr, out: &mut String, paren: bool) {
        match &u.node {
            UnitNode::One => out.push('1'),
            UnitNode::Name(id) => out.push_str(&id.name),
            UnitNode::Mul(a, b) | UnitNode::Div(a, b) => {
                if paren {
                    out.push('(');
                }
                go(a, out, false);
                out.push(if matches!(u.node, UnitNode::Mul(..)) {
                    '*'
                } else {
                    '/'
                });
                go(b, out, true);
                if paren {
                    out.push(')');
                }
            }
            UnitNode::Pow(a, n, d) => {
                go(a, out, true);
                if *d == 1 {
                    out.push_str(&format!("^{n}"));
                } else {
                    out.push_str(&format!("^({n}/{d})"));
                }
            }
        }
    }
    let mut s = String::new();
    go(u, &mut s, false);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_recognises_derived_units() {
        let n = Dim::of(1, 1, -2, 0, 0);
        assert_eq!(n.to_string(), "N");
        assert_eq!(n.mul(&Dim::of(0, 1, 0, 0, 0)).to_string(), "N*m");
        assert_eq!(
            Dim::of(0, 1, 0, 0, 0).pow(Ratio::new(1, 2)).to_string(),
            "m^(1/2)"
        );
        assert_eq!(Dim::of(1, 0, -1, 0, 1).to_string(), "kg*K/s");
        assert_eq!(Dim::of(0, -2, -1, 0, 0).to_string(), "1/(m^2*s)");
    }

    #[test]
    fn ratios_normalise() {
        assert_eq!(Ratio::new(2, -4), Ratio { num: -1, den: 2 });
        assert_eq!(Ratio::from_f64(0.5), Some(Ratio::new(1, 2)));
        assert_eq!(Ratio::from_f64(0.123456), None);
    }
}
