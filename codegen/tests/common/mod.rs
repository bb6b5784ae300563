//! Shared test support: hand-built models, a small deterministic RNG and
//! finite-difference checks of the `Model` contract.
#![allow(dead_code)]

pub mod fd;
pub mod parse;

use vdm_codegen::ir::{ConstraintIr, ModelIr, OutputIr, RowIr};
use vdm_model::{ParamInfo, VarInfo, VarKind};

/// A deterministic xorshift64* generator.
pub struct Rng(u64);

impl Rng {
    /// A generator from a nonzero seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed.max(1))
    }
    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// A model written as text.
pub struct Spec<'a> {
    pub name: &'a str,
    pub states: &'a [&'a str],
    pub algebraic: &'a [&'a str],
    pub controls: &'a [&'a str],
    pub params: &'a [(&'a str, f64)],
    pub equations: &'a [(&'a str, &'a str)],
    pub constraints: &'a [(&'a str, &'a str, f64, f64)],
    pub objectives: &'a [(&'a str, &'a str)],
    pub outputs: &'a [(&'a str, &'a str)],
}

/// Builds the IR of a spec: the derivative of state `x` is written `der_x` in expressions.
pub fn build(spec: &Spec) -> ModelIr {
    let mut ir = ModelIr::new(spec.name);
    let ders: Vec<String> = spec.states.iter().map(|s| format!("der_{s}")).collect();
    let mut names: Vec<&str> = ders.iter().map(String::as_str).collect();
    for (i, s) in spec.states.iter().enumerate() {
        ir.vars.push(VarInfo::new(
            format!("der({s})"),
            VarKind::Derivative { state: i as u32 },
        ));
        let _ = s;
    }
    for s in spec.states {
        ir.vars.push(VarInfo::new(s.to_string(), VarKind::State));
        names.push(s);
    }
    for s in spec.algebraic {
        ir.vars
            .push(VarInfo::new(s.to_string(), VarKind::Algebraic));
        names.push(s);
    }
    for s in spec.controls {
        ir.vars.push(VarInfo::new(s.to_string(), VarKind::Control));
        names.push(s);
    }
    let pnames: Vec<&str> = spec.params.iter().map(|p| p.0).collect();
    for (n, d) in spec.params {
        ir.params
            .push(ParamInfo::new(n.to_string(), format!("test.{n}"), *d));
    }
    let mut e = |src: &str| parse::expr(&mut ir.dag, src, &names, &pnames);
    let equations: Vec<RowIr> = spec
        .equations
        .iter()
        .map(|(n, s)| RowIr::new(*n, e(s)))
        .collect();
    let constraints: Vec<ConstraintIr> = spec
        .constraints
        .iter()
        .map(|(n, s, lower, upper)| ConstraintIr::new(*n, e(s), *lower, *upper))
        .collect();
    let objectives: Vec<RowIr> = spec
        .objectives
        .iter()
        .map(|(n, s)| RowIr::new(*n, e(s)))
        .collect();
    let outputs: Vec<OutputIr> = spec
        .outputs
        .iter()
        .map(|(n, s)| OutputIr::new(*n, e(s)))
        .collect();
    ir.equations = equations;
    ir.constraints = constraints;
    ir.objectives = objectives;
    ir.outputs = outputs;
    ir
}

/// The tyre parameters (B, C, E, mu0, mu_slope, ks, eps) with their values.
pub const TYRE_PARAMS: &[(&str, f64)] = &[
    ("B", 12.0),
    ("C", 1.6),
    ("E", 0.3),
    ("mu0", 1.75),
    ("mu_slope", -1.5e-4),
    ("ks", 0.9),
    ("eps", 1e-5),
];

/// Total slip `s`.
pub const SLIP: &str = "sqrt(sx^2 + sy^2 + eps^2)";

/// The Magic Formula force `Ft` on total slip.
pub fn tyre_force() -> String {
    let bs = format!("B * {SLIP}");
    format!("(mu0 + mu_slope * Fz) * Fz * sin(C * atan({bs} - E * ({bs} - atan({bs}))))")
}

/// The combined-slip Magic Formula tyre: controls `sx, sy, Fz`, algebraic `Fx, Fy`.
pub fn tyre() -> ModelIr {
    let ft = tyre_force();
    let fx = format!("Fx + sx / {SLIP} * {ft}");
    let fy = format!("Fy + ks * (sy / {SLIP}) * {ft}");
    build(&Spec {
        name: "tyre",
        states: &[],
        algebraic: &["Fx", "Fy"],
        controls: &["sx", "sy", "Fz"],
        params: TYRE_PARAMS,
        equations: &[("fx", &fx), ("fy", &fy)],
        constraints: &[("friction", "Fx^2 + Fy^2", f64::NEG_INFINITY, 2.5e7)],
        objectives: &[("effort", "1e-6 * Fx^2 + sy^2")],
        outputs: &[("Ft", &ft), ("s", SLIP)],
    })
}

/// A random point of the tyre model: `[Fx, Fy, sx, sy, Fz]`.
pub fn tyre_point(rng: &mut Rng) -> Vec<f64> {
    vec![
        rng.range(-3000.0, 3000.0),
        rng.range(-3000.0, 3000.0),
        rng.range(-0.3, 0.3),
        rng.range(-0.3, 0.3),
        rng.range(500.0, 4000.0),
    ]
}

/// A small DAE: states `x, w`, algebraic `z`, control `u`.
pub fn small() -> ModelIr {
    build(&Spec {
        name: "small",
        states: &["x", "w"],
        algebraic: &["z"],
        controls: &["u"],
        params: &[("k", 9.81), ("c", 0.5)],
        equations: &[
            ("kin", "der_x - w"),
            ("dyn", "der_w + k * sin(x) + c * w - u * z"),
            ("alg", "z - (1 + x^2)"),
        ],
        constraints: &[("power", "u * w", -1.0, 1.0)],
        objectives: &[("effort", "u^2")],
        outputs: &[("energy", "w^2 / 2 - k * cos(x)")],
    })
}

/// A model using every operator: controls `a, b, c` drawn in `[-1, 1]`.
pub fn all_ops() -> ModelIr {
    build(&Spec {
        name: "all_ops",
        states: &[],
        algebraic: &[],
        controls: &["a", "b", "c"],
        params: &[("k", 0.7)],
        equations: &[],
        constraints: &[
            ("trig", "tan(a) + atan(b) * exp(c) - cos(a * b)", -1.0, 1.0),
            (
                "logs",
                "log(1 + a^2) * sqrt(2 + b) + tanh(c * k)",
                0.0,
                f64::INFINITY,
            ),
            (
                "kinks",
                "abs(a - b) + min(a, c) * max(b, c) + abs(c)",
                f64::NEG_INFINITY,
                3.0,
            ),
        ],
        objectives: &[
            (
                "pows",
                "atan2(a, 2 + b) + a^3 + (2 + b)^c + (2 + c)^1.7 + b^5 - 1 / (3 + c) + a^(-2) * 0",
            ),
            (
                "branches",
                "if(a < b, a * b, sin(c)) + smin(a, b, 0.1) * smax(b, c, 0.2) * smin(c, 0.3, k)",
            ),
            (
                "logic",
                "if(and(a > 0, not(b > 0)), c^2, or(a < c, b != 0) * a * exp(b))",
            ),
            ("quot", "a / (2 + b) - (a * c) / (3 + sin(b)) + (2 + a)^k"),
        ],
        outputs: &[("sum", "a + b + c")],
    })
}

/// A random point of `all_ops`.
pub fn all_ops_point(rng: &mut Rng) -> Vec<f64> {
    (0..3).map(|_| rng.range(-1.0, 1.0)).collect()
}

/// A random point of `small`: `[der_x, der_w, x, w, z, u]`.
pub fn small_point(rng: &mut Rng) -> Vec<f64> {
    (0..6).map(|_| rng.range(-2.0, 2.0)).collect()
}

/// Random multipliers.
pub fn lambdas(rng: &mut Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.range(-2.0, 2.0)).collect()
}

/// A model whose parameters stand in every operand position of the operators
/// (bases and exponents, divisors, branch conditions, kink arguments, smoothing
/// widths), to check the parameter derivatives: controls `x, y` in `[0.5, 1.5]`,
/// parameters `a, b, e` near 1.
pub fn param_ops() -> ModelIr {
    build(&Spec {
        name: "param_ops",
        states: &["s"],
        algebraic: &[],
        controls: &["x", "y"],
        params: &[("a", 1.3), ("b", 0.8), ("e", 0.2)],
        equations: &[("ds", "der_s - a * s * x + b^2 * sin(a * y)")],
        constraints: &[
            (
                "quot",
                "x / a + a / (b + x) - log(a * x) * sqrt(b + y)",
                -10.0,
                10.0,
            ),
            (
                "pows",
                "x^a + a^x + (b * y)^(e + x) + atan2(a, y) * atan(b * x)",
                0.0,
                20.0,
            ),
            (
                "kinks",
                "abs(a - x) + min(b, y) * max(a * x, y) + if(x < b, a * y^2, exp(b * y))",
                f64::NEG_INFINITY,
                5.0,
            ),
        ],
        objectives: &[
            (
                "smooth",
                "smin(x, a, e) * smax(b, y, e) + tanh(e * x * y) * tan(b * 0.5)",
            ),
            ("cos_only", "cos(x) * e + y * (a - a)"),
        ],
        outputs: &[("ab", "a * b")],
    })
}

/// A random point of `param_ops`: `[der_s, s, x, y]`.
pub fn param_ops_point(rng: &mut Rng) -> Vec<f64> {
    (0..4).map(|_| rng.range(0.5, 1.5)).collect()
}

/// A model whose rows select, with `if`, `min` and `max`, a finite branch
/// at every point of [`untaken_point`], and leave out one that is infinite or
/// NaN there (or whose derivatives are): `1 / b` at `b = 0`, `sqrt` and `log`
/// of negative numbers, nested selects, a node shared by two untaken
/// branches, one node in both branches of an `if`. Controls `a, b`,
/// parameter `k`.
pub fn untaken() -> ModelIr {
    build(&Spec {
        name: "untaken",
        states: &[],
        algebraic: &[],
        controls: &["a", "b"],
        params: &[("k", 0.7)],
        equations: &[],
        constraints: &[
            ("if_inf", "if(a < 1, 3 * a^2 * b * k, k / b)", -10.0, 10.0),
            ("if_nan", "if(a < 1, a * b, sqrt(b - 2) * k)", -10.0, 10.0),
            ("min_inf", "min(2 + a * b, k / b^2)", -10.0, 10.0),
            ("max_nan", "max(a * b * k, log(b - 2))", -10.0, 10.0),
        ],
        objectives: &[
            (
                "nested",
                "if(a < 0, if(b < 3, a * b^2, log(b - 3)), if(b > 2, sqrt(b - 2), a^2 * exp(b)))",
            ),
            ("shared", "if(a < 1, a, 1 / b) * if(a < 2, b * k, 1 / b)"),
            ("abs_branch", "if(a < 1, k * a * b^2, abs(1 / b))"),
            ("both_sides", "if(a < 0, sin(a * b), cos(a * b)) * k"),
        ],
        outputs: &[],
    })
}

/// A point of [`untaken`]: `[a, b]` with `a` in `[-1, 0.9]` and `b = 0` for
/// every other point, else `b` in `[-1, 1]`.
pub fn untaken_point(rng: &mut Rng) -> Vec<f64> {
    let a = rng.range(-1.0, 0.9);
    let b = rng.range(-1.0, 1.0);
    vec![a, if rng.unit() < 0.5 { 0.0 } else { b }]
}

/// `tests/fixtures/untaken.vdm`.
pub fn untaken_fixture() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/untaken.vdm")
}

/// The models of `tests/fixtures/untaken.vdm`, lowered as a solve of one of
/// its problems lowers them.
pub fn untaken_fixture_models() -> Vec<ModelIr> {
    let checked = vdm_dsl::check_files(&[untaken_fixture()]);
    assert!(!checked.has_errors(), "{}", checked.render());
    let program = checked.program.expect("a checked program");
    program
        .models
        .iter()
        .map(|m| vdm_codegen::lower::lower(&program, m, None).expect("lowers"))
        .collect()
}
