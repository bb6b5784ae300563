//! Issue 20, "no silent wrong answer, no crash, on any input", for the
//! front end: input nested or chained without bound gives a diagnostic (or
//! passes) on a test thread's small stack; constant values that mean
//! nothing, and values that contradict a declaration, are errors; the
//! syntax the documentation promises parses; what the solver would refuse
//! is refused by the checker; invisible characters are named; parameters
//! have valid ranges. Rendered diagnostics are snapshotted.

use vdm_dsl::checked::{Objective, Program};
use vdm_dsl::Checked;

fn check(src: &str) -> Checked {
    vdm_dsl::check_source("t.vdm", src, &[])
}

fn codes(c: &Checked) -> Vec<&'static str> {
    c.diagnostics.iter().map(|d| d.code()).collect()
}

/// The program of a source that must check without errors.
fn ok(src: &str) -> Program {
    let c = check(src);
    assert!(!c.has_errors(), "{}", c.render());
    c.program.expect("a program")
}

/// The rendered diagnostics of a source that must give `code`.
fn bad(src: &str, code: &str) -> String {
    let c = check(src);
    let text = c.render();
    assert!(
        codes(&c).contains(&code),
        "expected `{code}`, got {:?}\n{text}",
        codes(&c)
    );
    text
}

/// A point mass on a line, with bounds on its speed and force.
const MASS: &str = "model mass {
    state x: m;
    state u: m/s (min = 1, max = 30);
    control F: N (min = -100, max = 100);
    parameter m_car: kg = 250 (min = 1 kg);
    equation der(x) = u;
    equation m_car * der(u) = F;
}
";

fn problem(body: &str) -> String {
    format!("{MASS}problem p {{\n    model mass;\n{body}}}\n")
}

// ------------------------------------------------------------ 1. no crash

/// Checks `text` on this (test) thread and requires a clean outcome: a
/// program, or errors that render; `deep` requires a nesting error.
fn survives(text: &str, deep: bool) -> Checked {
    let c = check(text);
    let rendered = c.render();
    if deep {
        assert!(
            rendered.contains("nested too deeply"),
            "{}",
            &rendered[..rendered.len().min(2000)]
        );
    }
    if !c.has_errors() {
        assert!(c.program.is_some());
    }
    c
}

fn equation(rhs: &str) -> String {
    format!("model m {{\n    state x: m;\n    equation der(x) = {rhs};\n}}\n")
}

#[test]
fn a_long_sum_is_an_error_not_a_crash() {
    let terms = " + 1 [m/s]".repeat(12_000);
    survives(&equation(&format!("0 [m/s]{terms}")), true);
    // A long sum within the limit passes.
    let terms = " + 1 [m/s]".repeat(400);
    assert!(!survives(&equation(&format!("0 [m/s]{terms}")), false).has_errors());
}

#[test]
fn long_else_if_chains_are_an_error_not_a_crash() {
    for n in [600, 5_000] {
        let chain = "if x > 1 m then 1 [m/s] else ".repeat(n);
        let c = survives(&equation(&format!("{chain}0 [m/s]")), true);
        // The error is where the nesting passes the limit, not far beyond.
        let d = &c.diagnostics[0];
        assert!(d.span().start < 6_000, "{}", d.message());
    }
    let chain = "if x > 1 m then 1 [m/s] else ".repeat(100);
    assert!(!survives(&equation(&format!("{chain}0 [m/s]")), false).has_errors());
}

#[test]
fn long_unary_chains_are_an_error_not_a_crash() {
    survives(&equation(&format!("{}1 [m/s]", "- ".repeat(100_000))), true);
    survives(
        &equation(&format!(
            "if {}x > 1 m then 1 [m/s] else 0 [m/s]",
            "not ".repeat(100_000)
        )),
        true,
    );
    survives(
        &equation(&format!("1 [m/s] * 2{}", "^1".repeat(100_000))),
        true,
    );
}

#[test]
fn deep_calls_brackets_and_units_are_an_error_not_a_crash() {
    let calls = format!(
        "function f(y: m) -> m = y;\n{}",
        equation(&format!(
            "{}x{} / 1 s",
            "f(".repeat(10_000),
            ")".repeat(10_000)
        ))
    );
    survives(&calls, true);
    survives(
        &equation(&format!(
            "{}1 [m/s]{}",
            "(".repeat(100_000),
            ")".repeat(100_000)
        )),
        true,
    );
    survives(
        &format!(
            "model m {{\n    state x: {};\n    equation der(x) = 0;\n}}\n",
            ["m"; 20_000].join("*")
        ),
        true,
    );
    survives(
        &equation(&format!("1 {} / 1 s", ["m"; 20_000].join("*"))),
        true,
    );
}

#[test]
fn deep_ifs_in_lets_are_an_error_not_a_crash() {
    // Nested in one let.
    let mut e = String::from("x");
    for _ in 0..1_000 {
        e = format!("if x > 1 m then ({e}) else x");
    }
    survives(
        &format!(
            "model m {{\n    state x: m;\n    let a = {e};\n    equation der(x) = a / 1 s;\n}}\n"
        ),
        true,
    );
    // Chained through lets: each is shallow, together they are deep.
    let mut t = String::from("model m {\n    state x: m;\n    let a0 = x;\n");
    for i in 1..3_000 {
        t += &format!("    let a{i} = if x > 1 m then a{} else x;\n", i - 1);
    }
    t += "    equation der(x) = a2999 / 1 s;\n}\n";
    survives(&t, true);
}

#[test]
fn long_chains_of_lets_functions_models_and_imports_are_errors_not_crashes() {
    let mut lets = String::from("model m {\n    state x: m;\n    let a0 = x;\n");
    for i in 1..5_000 {
        lets += &format!("    let a{i} = a{} + 1 m;\n", i - 1);
    }
    lets += "    equation der(x) = a4999 / 1 s;\n}\n";
    survives(&lets, true);

    let mut fns = String::from("function f0(y: m) -> m = y;\n");
    for i in 1..1_000 {
        fns += &format!("function f{i}(y: m) -> m = f{}(y) + 1 m;\n", i - 1);
    }
    fns += &equation("f999(x) / 1 s");
    survives(&fns, true);
    // Within the compiler's inlining limit, a chain of calls passes.
    let mut fns = String::from("function f0(y: m) -> m = y;\n");
    for i in 1..200 {
        fns += &format!("function f{i}(y: m) -> m = f{}(y) + 1 m;\n", i - 1);
    }
    fns += &equation("f199(x) / 1 s");
    assert!(!survives(&fns, false).has_errors());

    let mut models = equation("0 [m/s]").replacen("model m ", "model m0 ", 1);
    for i in 1..1_000 {
        models += &format!("model m{i} extends m{} {{}}\n", i - 1);
    }
    survives(&models, true);

    let mut files: Vec<(String, String)> = Vec::new();
    for i in 1..1_000 {
        files.push((format!("f{i}.vdm"), format!("import \"f{}.vdm\";\n", i + 1)));
    }
    files.push(("f1000.vdm".into(), String::new()));
    let others: Vec<(&str, &str)> = files
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    let c = vdm_dsl::check_source("root.vdm", "import \"f1.vdm\";\n", &others);
    assert!(c.render().contains("nested too deeply"));
}

#[test]
fn a_model_with_thousands_of_equations_checks() {
    // The last equation's matching runs through every other equation.
    let n = 5_000;
    let mut t = String::from("model big {\n");
    for k in 1..=n {
        t += &format!("    algebraic z{k}: m;\n");
    }
    for k in 1..n {
        t += &format!("    equation z{k} + z{} = 0 m;\n", k + 1);
    }
    t += "    equation z1 = 1 m;\n}\n";
    assert!(!survives(&t, false).has_errors());
}

#[test]
fn snapshot_nested_too_deeply() {
    let chain = "if x > 1 m then 1 [m/s] else ".repeat(600);
    let a = bad(&equation(&format!("{chain}0 [m/s]")), "syntax");
    let a = a.lines().next().unwrap_or("").to_string();
    let b = bad(
        &equation(&format!("0 [m/s]{}", " + 1 [m/s]".repeat(12_000))),
        "syntax",
    );
    let b = b.lines().next().unwrap_or("").to_string();
    let mut lets = String::from("model m {\n    state x: m;\n    let a0 = x;\n");
    for i in 1..1_100 {
        lets += &format!("    let a{i} = a{} + 1 m;\n", i - 1);
    }
    lets += "    equation der(x) = a1099 / 1 s;\n}\n";
    let c = bad(&lets, "too-deep");
    insta::assert_snapshot!("nested_too_deeply", format!("{a}\n{b}\n{c}"));
}

// ------------------------------------------------ 2. meaningless constants

#[test]
fn meaningless_constants_are_bad_values() {
    for (src, needle) in [
        ("constant c: m = 1 m / 0;", "division by zero in `1 / 0`"),
        (
            "constant c = sqrt(-4);",
            "the square root of a negative number in `sqrt(-4)`",
        ),
        ("constant c = log(0);", "the logarithm of zero in `log(0)`"),
        ("constant c = 10^400;", "overflow in `10 ^ 400`"),
        ("constant c = 0 / 0;", "`0 / 0` is not a number"),
        ("constant c = inf - inf;", "`inf - inf` is not a number"),
        (
            "constant c = (-8)^(1/3);",
            "a negative number to a fractional power",
        ),
        ("parameter p: m = 1 m / 0;", "division by zero"),
        (
            "parameter p: m = 1 m (max = exp(1000) * 1 m);",
            "overflow in `exp(1000)`",
        ),
    ] {
        let text = bad(src, "bad-value");
        assert!(text.contains(needle), "{src}: {text}");
    }
    // `inf` as written, and arithmetic on it that means something, stay.
    ok("constant c = 2 * inf;\nconstant d = -inf;\n");
}

#[test]
fn meaningless_problem_values_are_bad_values() {
    for (body, needle) in [
        (
            "    bound u in [2 m/s, 1 m/s];\n",
            "the range [2 m/s, 1 m/s] of `u` is empty",
        ),
        (
            "    initial x in [1 m, -1 m];\n",
            "the range [1 m, -1 m] of `x` is empty",
        ),
        ("    initial u = inf;\n", "must be a finite number, not inf"),
        ("    final x = 1 m / 0;\n", "division by zero"),
        ("    set m_car = 1 kg / 0;\n", "division by zero"),
        (
            "    fix F = sqrt(-1) * 1 N;\n",
            "the square root of a negative number",
        ),
        ("    minimize (1/0) * final_time;\n", "division by zero"),
        (
            "    time = inf;\n",
            "the final time must be a finite number",
        ),
        (
            "    time in [-1 s, 2 s];\n",
            "the final time cannot be negative",
        ),
    ] {
        let text = bad(&problem(body), "bad-value");
        assert!(text.contains(needle), "{body}: {text}");
    }
    // A constraint whose constant side means nothing would lose its bound.
    let text = bad(
        "model m {\n    state x: m;\n    equation der(x) = 1 [m/s];\n    constraint x <= 1 m / 0;\n}\n",
        "bad-value",
    );
    assert!(text.contains("a side of this constraint cannot be computed"));
}

#[test]
fn snapshot_bad_values() {
    let a = bad("constant c: m = 1 m / 0;\n", "bad-value");
    let b = bad(&problem("    bound u in [2 m/s, 1 m/s];\n"), "bad-value");
    let c = bad("constant big = 10^400;\n", "bad-value");
    insta::assert_snapshot!("bad_values", format!("{a}{b}{c}"));
}

// ------------------------------------ 3. conditions against the bounds

#[test]
fn fixed_conditions_outside_the_bounds_are_conflicts() {
    for (body, needle) in [
        (
            "    initial u = 0 m/s;\n",
            "`initial u = 0 m/s` is below 1 m/s, the lower bound of `u`",
        ),
        (
            "    final u = 40 m/s;\n",
            "`final u = 40 m/s` is above 30 m/s, the upper bound of `u`",
        ),
        (
            "    bound x in [1 m, 2 m];\n    initial x = 0 m;\n",
            "`initial x = 0 m` is below 1 m, the lower bound of `x`",
        ),
        (
            "    initial x = 3 m;\n    bound x in [1 m, 2 m];\n",
            "`initial x = 3 m` is above 2 m",
        ),
        (
            "    initial u in [40 m/s, 50 m/s];\n",
            "`initial u in [40 m/s, 50 m/s]` leaves no value within [1 m/s, 30 m/s]",
        ),
        (
            "    bound u in [31 m/s, 40 m/s];\n",
            "`bound u in [31 m/s, 40 m/s]` leaves no value within [1 m/s, 30 m/s]",
        ),
        (
            "    fix F = 200 N;\n",
            "`fix F = 200 N` is outside [-100 N, 100 N], the bounds of control `F`",
        ),
    ] {
        let text = bad(&problem(body), "conflict");
        assert!(text.contains(needle), "{body}: {text}");
    }
    // Within the bounds, and values that use a parameter (judged at run time), pass.
    ok(&problem(
        "    initial u = 1 m/s;\n    final u in [0 m/s, 2 m/s];\n    bound x in [0 m, 10 m];\n    initial x = 0 m;\n",
    ));
    ok(&problem("    initial u = m_car * 0 [m/(s*kg)];\n"));
}

#[test]
fn a_lateral_offset_off_the_road_is_a_conflict() {
    let src = "model car {
    state X: m;
    state Y: m;
    equation der(X) = 1 [m/s];
    equation der(Y) = 0 [m/s];
}
track t {
    width 8 m;
    margin 1 m;
    straight 10 m;
}
problem p {
    model car;
    track t;
    initial w = 5 m;
}
";
    let text = bad(src, "conflict");
    assert!(text.contains("`initial w = 5 m` is above 3 m"), "{text}");
    ok(&src.replace("initial w = 5 m", "initial w in [-1 m, 1 m]"));
}

#[test]
fn snapshot_conflicts() {
    let a = bad(&problem("    initial u = 0 m/s;\n"), "conflict");
    let b = bad(
        &problem("    bound u in [1 m/s, 2 m/s];\n    final u = 3 m/s;\n"),
        "conflict",
    );
    insta::assert_snapshot!("conflicts", format!("{a}{b}"));
}

// ------------------------------------------------- 4. `controls constant`

#[test]
fn controls_constant_and_linear_parse() {
    let p = ok(&format!(
        "{}problem q extends p {{\n    controls constant;\n}}\n",
        problem("    controls linear;\n")
    ));
    let by = |n: &str| p.problems.iter().find(|q| q.name == n).unwrap();
    assert_eq!(by("p").controls, "linear");
    assert_eq!(by("q").controls, "constant");
    bad(&problem("    controls cubic;\n"), "unknown-choice");
}

// ---------------------------------------- 5. a sign on the first term

#[test]
fn the_first_objective_term_may_carry_a_sign() {
    let p = ok(&problem("    minimize -terminal(x) + 2 * final_time;\n"));
    assert_eq!(
        p.problems[0].objective.first(),
        Some(&Objective::Terminal(
            -1.0,
            vdm_dsl::checked::CExpr::Ref(vdm_dsl::checked::Ref::State(0))
        ))
    );
    let p = ok(&problem("    minimize +final_time;\n"));
    assert_eq!(p.problems[0].objective, vec![Objective::FinalTime(1.0)]);
}

// ------------------------------- 6. what the solver refuses, refused here

#[test]
fn terminal_takes_a_state() {
    for (term, what) in [
        ("terminal(F)", "not a control"),
        ("terminal(x + x)", "not an expression"),
        ("terminal(m_car)", "not a constant or parameter"),
    ] {
        let text = bad(&problem(&format!("    minimize {term};\n")), "unsupported");
        assert!(text.contains(what), "{term}: {text}");
    }
    ok(&problem("    minimize -2 * terminal(x) + terminal(u);\n"));
}

#[test]
fn a_fix_in_time_needs_a_fixed_final_time() {
    let text = bad(
        &problem("    fix F = if time < 1 s then 1 N else 0 N;\n"),
        "unsupported",
    );
    assert!(text.contains("fixed final time"));
    ok(&problem(
        "    fix F = if time < 1 s then 1 N else 0 N;\n    time = 2 s;\n",
    ));
}

#[test]
fn a_model_on_a_track_cannot_name_a_variable_s_or_w() {
    let src = "model car {
    state X: m;
    state Y: m;
    state s: m;
    equation der(X) = 1 [m/s];
    equation der(Y) = 0 [m/s];
    equation der(s) = 1 [m/s];
}
track t {
    width 4 m;
    straight 10 m;
}
problem p {
    model car;
    track t;
}
";
    let text = bad(src, "conflict");
    assert!(text.contains("has a variable named `s`"), "{text}");
}

#[test]
fn snapshot_unsupported() {
    let a = bad(&problem("    minimize terminal(x + x);\n"), "unsupported");
    let b = bad(
        &problem("    fix F = if time < 1 s then 1 N else 0 N;\n"),
        "unsupported",
    );
    insta::assert_snapshot!("unsupported", format!("{a}{b}"));
}

// ------------------------------------------- 7. invisible characters

#[test]
fn invisible_characters_are_named() {
    for (src, needle) in [
        (
            "\u{feff}constant c = 1;\n",
            "a UTF-8 byte-order mark (U+FEFF) at the start of the file: save the file without BOM",
        ),
        (
            "constant c = 1;\n\u{0}\u{0}\u{0}",
            "a NUL byte (U+0000): is this a binary file?",
        ),
        ("constant c\u{200b} = 1;\n", "a zero-width space (U+200B)"),
        ("constant c =\u{a0}1;\n", "a no-break space (U+00A0)"),
        ("constant c = 1;\u{7};\n", "a control character (U+0007)"),
        (
            "constant c = 1;\n\u{202e}",
            "a text-direction control character (U+202E)",
        ),
    ] {
        let text = bad(src, "syntax");
        assert!(text.contains(needle), "{src:?}: {text}");
    }
}

#[test]
fn snapshot_invisible_characters() {
    let a = bad("\u{feff}constant c = 1;\n", "syntax");
    let b = bad("constant c = 1;\n\u{0}", "syntax");
    insta::assert_snapshot!("invisible_characters", format!("{a}{b}"));
}

// ------------------------------------------- 8. parameter valid ranges

#[test]
fn parameters_have_valid_ranges() {
    let p = ok("parameter mu: 1 = 1.5 (min = 0, max = 3);\nparameter k: 1 = 0.5 (max = 1);\n");
    let mu = &p.params[0];
    assert_eq!((mu.min, mu.max), (Some(0.0), Some(3.0)));
    assert_eq!((p.params[1].min, p.params[1].max), (None, Some(1.0)));

    let text = bad("parameter m: kg = 0 (min = 1 kg);\n", "bad-value");
    assert!(
        text.contains("the default value 0 kg is outside [1 kg, inf], the valid range of parameter `m` (key `m`)"),
        "{text}"
    );
    let text = bad(
        "group chassis {\n    parameter m: kg = 5 (min = 10, max = 1);\n}\n",
        "bad-value",
    );
    assert!(text.contains("has `min` 10 above `max` 1"), "{text}");

    let text = bad(&problem("    set m_car = 0 kg;\n"), "conflict");
    assert!(
        text.contains("`set m_car = 0 kg` is outside [1 kg, inf], the valid range of parameter `m_car` (key `m_car`)"),
        "{text}"
    );
    ok(&problem("    set m_car = 300 kg;\n"));
}

#[test]
fn snapshot_parameter_ranges() {
    let a = bad("parameter m: kg = 0 (min = 1 kg);\n", "bad-value");
    let b = bad(&problem("    set m_car = 0 kg;\n"), "conflict");
    insta::assert_snapshot!("parameter_ranges", format!("{a}{b}"));
}

/// A stadium of four pieces and a point driven round it in s.
fn stadium(grid: &str) -> String {
    format!(
        "track stadium {{
    width 6 m;
    straight 100 m;
    arc left 30 m 180 deg;
    straight 100 m;
    arc left 30 m 180 deg;
}}
model point {{
    state X: m;
    state Y: m;
    state psi: rad;
    state u: m/s (min = 1, start = 15);
    control ax: m/s^2 (min = -10, max = 5);
    control c: 1/m (min = -0.2, max = 0.2);
    equation der(X) = u * cos(psi);
    equation der(Y) = u * sin(psi);
    equation der(psi) = u * c;
    equation der(u) = ax;
}}
problem lap {{
    model point;
    track stadium;
    independent s;
    periodic;
    minimize final_time;
    {grid}
}}
"
    )
}

#[test]
fn a_spatial_grid_gives_every_piece_of_its_track_an_interval() {
    // With 1 interval the arcs were sampled at no point and the lap
    // "solved" in 24 us.
    let text = bad(&stadium("intervals 100 after 3;"), "bad-value");
    assert!(text.contains("a grid of 3 intervals"), "{text}");
    assert!(text.contains("use at least 4"), "{text}");
    insta::assert_snapshot!("spatial_grid_coarser_than_its_track", text);
    ok(&stadium("intervals 4;"));
    // Half the track (one straight and one arc): two pieces.
    ok(
        &stadium("intervals 2;\n    initial s = 0 m;\n    final s = 100 m + pi * 30 m;")
            .replace("    periodic;\n", ""),
    );
}

#[test]
fn a_spatial_horizon_stays_on_its_track() {
    // From s = -50 m the stadium's first straight ran on backwards, and a
    // periodic speed there made the "lap" take 70 us; past its end the
    // pieces continue as a straight as well.
    let before = bad(
        &stadium("intervals 100;\n    initial s = -50 m;\n    final s = 100 m;"),
        "bad-value",
    );
    assert!(
        before.contains("the horizon from s = -50 m to s = 100 m leaves track `stadium`"),
        "{before}"
    );
    let past = bad(
        &stadium("intervals 100;\n    initial s = 300 m;"),
        "bad-value",
    );
    assert!(past.contains("s = 300 m to s = 688.496"), "{past}");
    insta::assert_snapshot!("spatial_horizon_off_its_track", before);
}

#[test]
fn a_track_with_errors_of_its_own_is_not_also_called_open_or_too_short() {
    // `periodic` used to add "which is not closed" for a track whose file
    // or pieces had failed.
    let text = bad(
        &stadium("intervals 100;").replacen("straight 100 m", "straight 1e300 m", 1),
        "bad-value",
    );
    assert!(text.contains("at most 1e8 m"), "{text}");
    assert!(!text.contains("not closed"), "{text}");
    // Nor is its horizon judged against the pieces that are left.
    let text = bad(
        &stadium(
            "intervals 100;
    final s = 380 m;",
        )
        .replacen("straight 100 m", "straight 1e300 m", 1)
        .replace(
            "    periodic;
",
            "",
        ),
        "bad-value",
    );
    assert!(!text.contains("leaves track"), "{text}");
    let c = check(&stadium("intervals 100;").replacen("straight 100 m", "straight 90 m", 1));
    assert!(c.render().contains("not closed"), "{}", c.render());
}

#[test]
fn a_parameter_the_model_does_not_use_is_named_as_such_in_a_problem() {
    // Before, only "`dist` is not declared", beside a warning that the
    // parameter is never used, and docs that said its default was taken.
    let src = format!(
        "parameter dist: m = 8;\n{}",
        problem("    final x = dist;\n")
    );
    let text = bad(&src, "undeclared");
    assert!(
        text.contains("`dist` is a parameter that model `mass` does not use"),
        "{text}"
    );
}

#[test]
fn a_condition_on_an_algebraic_unknown_at_an_end_without_a_point_is_unsupported() {
    let model = "model m {\n    state x: m;\n    algebraic z: m;\n    control u: m/s (min = -1, max = 1);\n    equation der(x) = u;\n    equation z = x;\n}\n";
    let p = |scheme: &str, cond: &str| {
        format!("{model}problem p {{\n    model m;\n    scheme {scheme};\n    {cond};\n    time = 1 s;\n}}\n")
    };
    let text = bad(&p("midpoint", "final z = 0 m"), "unsupported");
    assert!(
        text.contains("the midpoint scheme has none at the end"),
        "{text}"
    );
    let text = bad(&p("radau3", "initial z = 0 m"), "unsupported");
    assert!(
        text.contains("the radau3 scheme has none at the start"),
        "{text}"
    );
    ok(&p("radau3", "final z = 0 m"));
    ok(&p("trapezoidal", "initial z = 0 m"));
}

#[test]
fn a_constraint_of_states_alone_under_the_midpoint_scheme_is_warned_of() {
    // Midpoint at 20 intervals: T = 14.988 s for an exact 15 s, with node
    // speeds up to 10.49 m/s against the 10 m/s of the constraint.
    let model = |c: &str| {
        format!("model cart {{\n    state x: m;\n    state v: m/s;\n    control u: m/s^2 (min = -1, max = 1);\n    let v2 = v * v;\n    equation der(x) = v;\n    equation der(v) = u;\n    {c}\n}}\n")
    };
    let problem = |scheme: &str| {
        format!("problem p {{\n    model cart;\n    scheme {scheme};\n    initial x = 0 m;\n    final x = 100 m;\n    time = 20 s;\n}}\n")
    };
    for c in [
        "constraint top: v <= 10 m/s;",
        "constraint top: v2 <= 100 [m^2/s^2];",
    ] {
        let src = format!("{}{}", model(c), problem("midpoint"));
        let checked = check(&src);
        assert!(
            codes(&checked).contains(&"state-constraint-off-nodes"),
            "{c}: {}",
            checked.render()
        );
        let src = format!("{}{}", model(c), problem("trapezoidal"));
        assert!(
            !codes(&check(&src)).contains(&"state-constraint-off-nodes"),
            "{c}"
        );
    }
    // A constraint with a control in it is the scheme's to impose at its points.
    let src = format!(
        "{}{}",
        model("constraint c: v * u <= 10 [m^2/s^3];"),
        problem("midpoint")
    );
    assert!(!codes(&check(&src)).contains(&"state-constraint-off-nodes"));
}
