//! Test helpers for the NLP solver tests (included with `#[path]` by the
//! `nlp_*` test files): hyper-dual numbers, which give exact first and second
//! derivatives of small test functions, and a dense [`TestProblem`] built
//! from them.
#![allow(dead_code)]

use std::ops::{Add, Div, Mul, Neg, Sub};

use vdm_runtime::nlp::ClosureProblem;

/// Hyper-dual number v + a e1 + b e2 + ab e1 e2 (e1^2 = e2^2 = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hd {
    pub v: f64,
    pub a: f64,
    pub b: f64,
    pub ab: f64,
}

pub fn c(v: f64) -> Hd {
    Hd {
        v,
        a: 0.0,
        b: 0.0,
        ab: 0.0,
    }
}

impl Hd {
    /// Applies a function with value g, first derivative g1, second g2 at self.v.
    fn chain(self, g: f64, g1: f64, g2: f64) -> Hd {
        Hd {
            v: g,
            a: g1 * self.a,
            b: g1 * self.b,
            ab: g1 * self.ab + g2 * self.a * self.b,
        }
    }
    pub fn powi(self, k: i32) -> Hd {
        let v = self.v;
        let g2 = if !(0..2).contains(&k) {
            (k * (k - 1)) as f64 * v.powi(k - 2)
        } else {
            0.0
        };
        let g1 = if k != 0 {
            k as f64 * v.powi(k - 1)
        } else {
            0.0
        };
        self.chain(v.powi(k), g1, g2)
    }
    pub fn sin(self) -> Hd {
        self.chain(self.v.sin(), self.v.cos(), -self.v.sin())
    }
    pub fn cos(self) -> Hd {
        self.chain(self.v.cos(), -self.v.sin(), -self.v.cos())
    }
    pub fn exp(self) -> Hd {
        let e = self.v.exp();
        self.chain(e, e, e)
    }
    pub fn ln(self) -> Hd {
        self.chain(self.v.ln(), 1.0 / self.v, -1.0 / (self.v * self.v))
    }
    pub fn sqrt(self) -> Hd {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s, -0.25 / (s * self.v))
    }
    fn recip(self) -> Hd {
        let v = self.v;
        self.chain(1.0 / v, -1.0 / (v * v), 2.0 / (v * v * v))
    }
}

impl Add for Hd {
    type Output = Hd;
    fn add(self, o: Hd) -> Hd {
        Hd {
            v: self.v + o.v,
            a: self.a + o.a,
            b: self.b + o.b,
            ab: self.ab + o.ab,
        }
    }
}
impl Sub for Hd {
    type Output = Hd;
    fn sub(self, o: Hd) -> Hd {
        self + (-o)
    }
}
impl Neg for Hd {
    type Output = Hd;
    fn neg(self) -> Hd {
        Hd {
            v: -self.v,
            a: -self.a,
            b: -self.b,
            ab: -self.ab,
        }
    }
}
impl Mul for Hd {
    type Output = Hd;
    fn mul(self, o: Hd) -> Hd {
        Hd {
            v: self.v * o.v,
            a: self.v * o.a + self.a * o.v,
            b: self.v * o.b + self.b * o.v,
            ab: self.v * o.ab + self.a * o.b + self.b * o.a + self.ab * o.v,
        }
    }
}
impl Div for Hd {
    type Output = Hd;
    #[allow(
        clippy::suspicious_arithmetic_impl,
        reason = "a hyper-dual quotient is the product with the reciprocal"
    )]
    fn div(self, o: Hd) -> Hd {
        self * o.recip()
    }
}
macro_rules! scalar_ops {
    ($($tr:ident $f:ident),*) => {$(
        impl $tr<f64> for Hd {
            type Output = Hd;
            fn $f(self, o: f64) -> Hd { self.$f(c(o)) }
        }
        impl $tr<Hd> for f64 {
            type Output = Hd;
            fn $f(self, o: Hd) -> Hd { c(self).$f(o) }
        }
    )*};
}
scalar_ops!(Add add, Sub sub, Mul mul, Div div);

pub type ObjFn = fn(&[Hd]) -> Hd;
pub type ConFn = fn(&[Hd], &mut [Hd]);

/// A small dense test problem with exact derivatives from hyper-dual numbers.
#[derive(Clone)]
pub struct TestProblem {
    pub name: &'static str,
    pub x0: Vec<f64>,
    pub xl: Vec<f64>,
    pub xu: Vec<f64>,
    pub gl: Vec<f64>,
    pub gu: Vec<f64>,
    pub obj: ObjFn,
    pub con: ConFn,
    /// Published optimal objective value.
    pub f_star: f64,
}

pub const INF: f64 = f64::INFINITY;

fn seeded(x: &[f64], i: usize, j: usize) -> Vec<Hd> {
    x.iter()
        .enumerate()
        .map(|(k, &v)| Hd {
            v,
            a: if k == i { 1.0 } else { 0.0 },
            b: if k == j { 1.0 } else { 0.0 },
            ab: 0.0,
        })
        .collect()
}

impl TestProblem {
    pub fn n(&self) -> usize {
        self.x0.len()
    }
    pub fn m(&self) -> usize {
        self.gl.len()
    }

    /// The problem as a [`ClosureProblem`] with dense patterns.
    pub fn problem(&self) -> ClosureProblem<'static> {
        let n = self.n();
        let m = self.m();
        let (obj, con) = (self.obj, self.con);
        let jac_pattern: Vec<(usize, usize)> =
            (0..m).flat_map(|i| (0..n).map(move |j| (i, j))).collect();
        let hess_pattern: Vec<(usize, usize)> =
            (0..n).flat_map(|i| (0..=i).map(move |j| (i, j))).collect();
        ClosureProblem::new(n, m)
            .with_start(self.x0.clone())
            .with_bounds(self.xl.clone(), self.xu.clone())
            .with_constraint_bounds(self.gl.clone(), self.gu.clone())
            .with_objective(
                move |x| obj(&seeded(x, usize::MAX, usize::MAX)).v,
                move |x, g| {
                    for (j, gj) in g.iter_mut().enumerate() {
                        *gj = obj(&seeded(x, j, usize::MAX)).a;
                    }
                },
            )
            .with_constraints(
                move |x, g| {
                    let mut out = vec![c(0.0); g.len()];
                    con(&seeded(x, usize::MAX, usize::MAX), &mut out);
                    for i in 0..g.len() {
                        g[i] = out[i].v;
                    }
                },
                jac_pattern,
                move |x, vals| {
                    let mut out = vec![c(0.0); m];
                    for j in 0..n {
                        con(&seeded(x, j, usize::MAX), &mut out);
                        for i in 0..m {
                            vals[i * n + j] = out[i].a;
                        }
                    }
                },
            )
            .with_hessian(hess_pattern, move |x, sigma, lambda, vals| {
                let mut out = vec![c(0.0); m];
                let mut k = 0;
                for i in 0..n {
                    for j in 0..=i {
                        let xs = seeded(x, i, j);
                        let mut h = sigma * obj(&xs).ab;
                        con(&xs, &mut out);
                        for r in 0..m {
                            h += lambda[r] * out[r].ab;
                        }
                        vals[k] = h;
                        k += 1;
                    }
                }
            })
    }
}

#[test]
fn hyper_dual_second_derivatives_are_exact() {
    // f = x0^2 x1 + sin(x1): d2f/dx0dx1 = 2 x0, d2f/dx1^2 = -sin(x1).
    let f = |x: &[Hd]| x[0] * x[0] * x[1] + x[1].sin();
    let x = [1.5, 0.7];
    assert!((f(&seeded(&x, 0, 1)).ab - 3.0).abs() < 1e-14);
    assert!((f(&seeded(&x, 1, 1)).ab + 0.7f64.sin()).abs() < 1e-14);
    assert!((f(&seeded(&x, 0, usize::MAX)).a - 2.0 * 1.5 * 0.7).abs() < 1e-14);
    let g = |x: &[Hd]| (x[0] / x[1]).ln() + x[0].sqrt() + x[1].powi(3);
    let h = g(&seeded(&x, 1, 1)).ab;
    assert!((h - (1.0 / (0.7 * 0.7) + 6.0 * 0.7)).abs() < 1e-12, "{h}");
}
