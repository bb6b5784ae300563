//! Rendered diagnostics of bad inputs, one per case: syntax errors, every
//! name error, every unit error, every structural error, problem errors and
//! warnings. Each case must produce its diagnostic (asserted by code), and
//! the rendered text is snapshotted.

use vdm_dsl::Severity;

/// Parameters the cases use, imported (so never reported unused).
const CAR: &str = "import \"car.vdm\";\n";

fn render(src: &str, others: &[(&str, &str)]) -> (String, Vec<&'static str>) {
    let mut files = vec![(
        "car.vdm",
        "parameter m: kg = 280;\nparameter k: N/m = 1000;\n",
    )];
    files.extend_from_slice(others);
    let c = vdm_dsl::check_source("bad.vdm", src, &files);
    let codes = c.diagnostics.iter().map(|d| d.code()).collect();
    (c.render(), codes)
}

macro_rules! bad {
    ($name:ident, $code:expr, $src:expr) => {
        bad!($name, $code, $src, &[]);
    };
    ($name:ident, $code:expr, $src:expr, $others:expr) => {
        #[test]
        fn $name() {
            let (text, codes) = render(&format!("{}{}", CAR, $src), $others);
            assert!(
                codes.contains(&$code),
                "expected `{}`, got {:?}\n{}",
                $code,
                codes,
                text
            );
            insta::assert_snapshot!(stringify!($name), text);
        }
    };
}

const OSC: &str = "model osc {\n    state x: m;\n    state v: m/s;\n    equation der(x) = v;\n    equation m * der(v) = -k * x;\n}\n";

// Syntax.
bad!(
    syntax_missing_semicolon,
    "syntax",
    "model osc {\n    state x: m\n    state v: m/s;\n}\n"
);
bad!(
    syntax_operator_without_operand,
    "syntax",
    "model osc {\n    state x: m;\n    equation der(x) = * 2;\n}\n"
);
bad!(
    syntax_unclosed_model,
    "syntax",
    "model osc {\n    state x: m;\n"
);
bad!(
    syntax_keyword_as_name,
    "syntax",
    "model osc {\n    state if: m;\n}\n"
);
bad!(
    syntax_nested_too_deeply,
    "syntax",
    &format!("constant c = {}1{};\n", "(".repeat(200), ")".repeat(200))
);

// Names.
bad!(name_undeclared_with_suggestion, "undeclared", "model osc {\n    state x: m;\n    state v: m/s;\n    equation der(x) = vv;\n    equation m * der(v) = -k * x;\n}\n");
bad!(
    name_undeclared_function,
    "undeclared",
    "model osc {\n    state x: m;\n    equation der(x) = spring(x);\n}\n"
);
bad!(
    name_duplicate,
    "duplicate",
    "model osc {\n    state x: m;\n    state x: m/s;\n    equation der(x) = 0;\n}\n"
);
bad!(
    name_shadowed_parameter,
    "shadowed",
    "function force(k: N/m, x: m) -> N = k * x;\n"
);
bad!(
    name_used_before_defined,
    "used-before-defined",
    "function f(x: m) -> m {\n    let a = b + x;\n    let b = x;\n    a\n}\n"
);
bad!(name_cyclic_let, "cyclic-let", "model osc {\n    state x: m;\n    let a = b + x;\n    let b = a;\n    equation der(x) = 0;\n}\n");
bad!(
    name_wrong_arity,
    "arity",
    "model osc {\n    state x: m;\n    equation der(x) = sin(x, x);\n}\n"
);
bad!(
    name_not_a_function,
    "not-a-function",
    "model osc {\n    state x: m;\n    equation der(x) = x(1);\n}\n"
);
bad!(
    name_function_as_value,
    "not-a-value",
    "function f(y: m) -> m = y;\nmodel osc {\n    state x: m;\n    equation der(x) = f;\n}\n"
);
bad!(
    name_recursive_function,
    "recursive-function",
    "function f(y: m) -> m = g(y);\nfunction g(y: m) -> m = f(y);\n"
);
bad!(
    name_needs_override,
    "needs-override",
    &format!("{OSC}model osc2 extends osc {{\n    state x: m;\n}}\n")
);
bad!(
    name_bad_override,
    "bad-override",
    &format!("{OSC}model osc2 extends osc {{\n    override let z = 1;\n}}\n")
);
bad!(
    name_override_kind,
    "override-kind",
    &format!("{OSC}model osc2 extends osc {{\n    override let x = 1 m;\n}}\n")
);
bad!(
    name_extends_cycle,
    "extends-cycle",
    "model a extends b {\n}\nmodel b extends a {\n}\n"
);
bad!(
    name_der_of_control,
    "der-of-non-state",
    "model osc {\n    state x: m;\n    control u: m/s;\n    equation der(x) = der(u);\n}\n"
);
bad!(
    name_der_in_function,
    "der-not-allowed",
    "function f(y: m) -> m/s = der(y);\n"
);
bad!(
    name_unknown_attribute,
    "unknown-attribute",
    "model osc {\n    state x: m (maximum = 3);\n    equation der(x) = 0;\n}\n"
);
bad!(
    name_bound_not_constant,
    "not-constant",
    "model osc {\n    state x: m (max = m * 1 m/kg);\n    equation der(x) = 0;\n}\n"
);

// Units.
bad!(
    unit_unknown,
    "unknown-unit",
    "model osc {\n    state x: meters;\n    equation der(x) = 0;\n}\n"
);
bad!(
    unit_not_si,
    "non-si-unit",
    "model osc {\n    state d: deg;\n    equation der(d) = 0;\n}\n"
);
bad!(unit_add_length_and_speed, "unit-mismatch", "model osc {\n    state x: m;\n    state v: m/s;\n    equation der(x) = v + x;\n    equation m * der(v) = -k * x;\n}\n");
bad!(
    unit_sin_of_length,
    "unit-expected",
    "model osc {\n    state x: m;\n    equation der(x) = sin(x) * 1 m/s;\n}\n"
);
bad!(
    unit_tanh_of_rate_hint,
    "unit-expected",
    "model spin {\n    state w: rad/s;\n    equation der(w) = tanh(10 * w) * 1 rad/s^2;\n}\n"
);
bad!(unit_equation_sides, "equation-units", "model osc {\n    state x: m;\n    state v: m/s;\n    equation der(x) = v;\n    equation der(v) = -k * x;\n}\n");
bad!(unit_non_constant_exponent, "non-constant-exponent", "model osc {\n    state x: m;\n    state n: 1;\n    equation der(n) = 0;\n    equation der(x) = x^n / 1 s;\n}\n");
bad!(
    unit_let_annotation,
    "unit-expected",
    "model osc {\n    state x: m;\n    let speed: m/s = x;\n    equation der(x) = speed;\n}\n"
);
bad!(
    unit_attribute,
    "unit-expected",
    "model osc {\n    state x: m (max = 3 s);\n    equation der(x) = 0;\n}\n"
);
bad!(
    unit_condition_as_number,
    "kind-mismatch",
    "model osc {\n    state x: m;\n    equation der(x) = (x < 1) * 1 m/s;\n}\n"
);
bad!(unit_function_argument, "unit-expected", "function spring(x: m) -> N = k * x;\nmodel osc {\n    state x: m;\n    state v: m/s;\n    equation der(x) = v;\n    equation m * der(v) = -spring(v);\n}\n");
bad!(
    unit_if_branches,
    "unit-mismatch",
    "model osc {\n    state x: m;\n    equation der(x) = if x > 0 then 1 m/s else 2 m;\n}\n"
);

// Structure.
bad!(structure_state_without_der, "state-without-der", "model osc {\n    state x: m;\n    state v: m/s;\n    equation der(x) = v;\n    equation v = 1 m/s;\n}\n");
bad!(
    structure_equation_count,
    "equation-count",
    "model osc {\n    state x: m;\n    state v: m/s;\n    equation der(x) = v;\n}\n"
);
bad!(structure_undetermined_and_redundant, "undetermined", "model osc {\n    state x: m;\n    algebraic z: m;\n    algebraic y: m;\n    equation der(x) = 1 m/s;\n    equation z + y = x;\n    equation der(x) = x / 1 s;\n}\n");
bad!(
    structure_constraint_shape,
    "constraint-shape",
    "model osc {\n    state x: m;\n    equation der(x) = 0;\n    constraint 0 <= x >= 1;\n}\n"
);

// Problems and tracks.
bad!(
    problem_missing_model,
    "missing",
    "problem p {\n    intervals 10;\n}\n"
);
bad!(
    problem_fix_of_state,
    "wrong-kind",
    &format!("{OSC}problem p {{\n    model osc;\n    fix x = 1 m;\n}}\n")
);
bad!(
    problem_unknown_scheme,
    "unknown-choice",
    &format!("{OSC}problem p {{\n    model osc;\n    scheme rk4;\n}}\n")
);
bad!(
    problem_guess_from_unknown,
    "undeclared",
    &format!("{OSC}problem p {{\n    model osc;\n    guess from q;\n}}\n")
);
bad!(
    problem_track_without_width,
    "missing",
    "track t {\n    straight 10 m;\n}\n"
);
bad!(
    problem_track_piece_beyond_the_earth,
    "bad-value",
    "track t {\n    width 6 m;\n    straight 1e300 m;\n    arc left 1e-300 m 90 deg;\n}\n"
);
bad!(
    problem_track_variables_without_track,
    "undeclared",
    &format!("{OSC}problem p {{\n    model osc;\n    initial s = 0 m;\n}}\n")
);
bad!(
    problem_negative_time,
    "bad-value",
    &format!("{OSC}problem p {{\n    model osc;\n    time = -1 s;\n}}\n")
);

bad!(
    problem_optimize_unknown_parameter,
    "undeclared",
    &format!("{OSC}problem p {{\n    model osc;\n    optimize mass in [1 kg, 2 kg];\n}}\n")
);
bad!(
    problem_optimize_and_set,
    "conflict",
    &format!("{OSC}problem p {{\n    model osc;\n    set k = 900 N/m;\n    optimize k in [500 N/m, 2000 N/m];\n}}\n")
);
bad!(
    problem_optimize_empty_range,
    "bad-value",
    &format!("{OSC}problem p {{\n    model osc;\n    optimize k in [2000 N/m, 500 N/m];\n}}\n")
);
// Files.
bad!(file_import_missing, "io", "import \"nowhere.vdm\";\n");
bad!(
    file_import_cycle,
    "import-cycle",
    "import \"other.vdm\";\n",
    &[("other.vdm", "import \"bad.vdm\";\n")]
);

// Warnings.
bad!(
    warning_unused_let,
    "unused-let",
    "model osc {\n    state x: m;\n    let unused = 2 * x;\n    equation der(x) = 1 m/s;\n}\n"
);
bad!(
    warning_unused_parameter_and_control,
    "unused-control",
    "model osc {\n    state x: m;\n    control u: 1;\n    equation der(x) = 1 m/s;\n}\n"
);

#[test]
fn warnings_alone_do_not_fail() {
    let c = vdm_dsl::check_source(
        "w.vdm",
        "model osc {\n    state x: m;\n    let unused = 2 * x;\n    equation der(x) = 1 m/s;\n}\n",
        &[],
    );
    assert!(!c.has_errors());
    assert!(c.program.is_some());
    assert!(c
        .diagnostics
        .iter()
        .all(|d| d.severity() == Severity::Warning));
}

#[test]
fn every_error_is_collected() {
    let src = "model osc {\n    state x: m;\n    state v: m/s;\n    equation der(x) = v + x;\n    equation der(v) = sin(x) * 1 m/s^2;\n    equation y = 1;\n}\n";
    let c = vdm_dsl::check_source("many.vdm", src, &[]);
    let codes: Vec<&str> = c.diagnostics.iter().map(|d| d.code()).collect();
    assert!(codes.contains(&"unit-mismatch"), "{codes:?}");
    assert!(codes.contains(&"unit-expected"), "{codes:?}");
    assert!(codes.contains(&"undeclared"), "{codes:?}");
}

#[test]
fn json_diagnostics_have_positions() {
    let c = vdm_dsl::check_source(
        "j.vdm",
        "model osc {\n    state x: m;\n    equation der(x) = x;\n}\n",
        &[],
    );
    let j: Vec<_> = c
        .diagnostics
        .iter()
        .map(|d| vdm_dsl::diagnostic::to_json(d, &c.sources))
        .collect();
    assert_eq!(j.len(), 1);
    assert_eq!(
        (j[0].line, j[0].column, j[0].code),
        (3, 5, "equation-units")
    );
}

/// A point on a closed ring, solved in s: the cases of `periodic` lists.
const RING: &str = "track ring {\n    width 6 m;\n    margin 0.5 m;\n    arc left 50 m 360 deg;\n}\nmodel point {\n    state X: m;\n    state Y: m;\n    state psi: rad;\n    state u: m/s (min = 1, start = 15);\n    control ax: m/s^2 (min = -10, max = 5);\n    control c: 1/m (min = -0.2, max = 0.2);\n    equation der(X) = u * cos(psi);\n    equation der(Y) = u * sin(psi);\n    equation der(psi) = u * c;\n    equation der(u) = ax;\n}\n";

bad!(
    periodic_names_a_control,
    "bad-value",
    format!("{RING}problem lap {{\n    model point;\n    track ring;\n    independent s;\n    periodic u, ax;\n    minimize final_time;\n    intervals 40;\n}}\n")
);
bad!(
    periodic_names_the_time,
    "bad-value",
    format!("{RING}problem lap {{\n    model point;\n    track ring;\n    independent s;\n    periodic time;\n    minimize final_time;\n    intervals 40;\n}}\n")
);
bad!(
    periodic_names_a_state_twice,
    "bad-value",
    format!("{RING}problem lap {{\n    model point;\n    track ring;\n    independent s;\n    periodic u, w, u;\n    minimize final_time;\n    intervals 40;\n}}\n")
);
// A horizon whose value has an error of its own gets that error alone (it
// used to add "the horizon from s = 0 m to s = 0 m is empty").
bad!(
    horizon_with_an_undeclared_name,
    "undeclared",
    format!("{RING}problem lap {{\n    model point;\n    track ring;\n    independent s;\n    periodic;\n    final s = frac * track_length;\n    minimize final_time;\n    intervals 40;\n}}\n")
);

// `mesh`: the rule, its length, and the spatial formulation it needs.
bad!(
    mesh_turning_without_a_length,
    "bad-value",
    format!("{RING}problem lap {{\n    model point;\n    track ring;\n    independent s;\n    periodic;\n    mesh turning;\n    minimize final_time;\n    intervals 40;\n}}\n")
);
bad!(
    mesh_turning_in_seconds,
    "unit-expected",
    format!("{RING}problem lap {{\n    model point;\n    track ring;\n    independent s;\n    periodic;\n    mesh turning 2 s;\n    minimize final_time;\n    intervals 40;\n}}\n")
);
bad!(
    mesh_of_an_unknown_rule,
    "unknown-choice",
    format!("{RING}problem lap {{\n    model point;\n    track ring;\n    independent s;\n    periodic;\n    mesh even;\n    minimize final_time;\n    intervals 40;\n}}\n")
);
bad!(
    mesh_in_time,
    "bad-value",
    format!("{RING}problem lap {{\n    model point;\n    track ring on (X, Y);\n    mesh uniform;\n    minimize final_time;\n    intervals 40;\n}}\n")
);
