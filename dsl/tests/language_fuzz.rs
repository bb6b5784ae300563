//! No input makes the front end panic or hang: random token soups and random
//! mutations (deletions, insertions, replacements) of the reference models
//! always end in a clean result, either a program or diagnostics that render.

use proptest::prelude::*;

const TOKENS: &[&str] = &[
    "model",
    "state",
    "algebraic",
    "control",
    "parameter",
    "constant",
    "let",
    "output",
    "equation",
    "constraint",
    "function",
    "problem",
    "track",
    "import",
    "group",
    "extends",
    "override",
    "der",
    "if",
    "then",
    "else",
    "and",
    "or",
    "not",
    "x",
    "y",
    "m",
    "s",
    "N",
    "rad",
    "deg",
    "kg",
    "pi",
    "sin",
    "smin",
    "(",
    ")",
    "{",
    "}",
    "[",
    "]",
    ";",
    ":",
    ",",
    "=",
    "==",
    "<=",
    ">=",
    "<",
    ">",
    "+",
    "-",
    "*",
    "/",
    "^",
    "->",
    "1",
    "2.5",
    "1e-4",
    "\"text\"",
    "///doc\n",
    "//c\n",
    "/*",
    "*/",
    "\n",
    " ",
    "fix",
    "initial",
    "final",
    "minimize",
    "rate",
    "final_time",
    "intervals",
    "scheme",
    "guess",
    "from",
    "in",
    "time",
    "straight",
    "arc",
    "left",
    "width",
    "\u{feff}",
    "\u{0}",
    "\u{200b}",
];

fn model_texts() -> Vec<String> {
    ["single_track", "four_wheel", "corner90", "stepsteer"]
        .iter()
        .map(|f| {
            std::fs::read_to_string(format!("{}/../models/{f}.vdm", env!("CARGO_MANIFEST_DIR")))
                .unwrap()
        })
        .collect()
}

fn run(text: &str) {
    let c = vdm_dsl::check_source("fuzz.vdm", text, &[]);
    // Rendering must work for whatever was found.
    let _ = c.render();
    if !c.has_errors() {
        assert!(c.program.is_some());
    }
}

/// Cuts a string at the closest char boundary at or below `i`.
fn floor(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn token_soup_never_panics(toks in proptest::collection::vec(0..TOKENS.len(), 0..120)) {
        let text: String = toks.iter().map(|&i| TOKENS[i]).collect::<Vec<_>>().join(" ");
        run(&text);
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,400}") {
        run(&text);
    }

    #[test]
    fn mutated_models_never_panic(which in 0usize..4, edits in proptest::collection::vec((0usize..20000, 0usize..40, 0..TOKENS.len(), 0u8..3), 1..6)) {
        let texts = model_texts();
        let mut text = texts[which].clone();
        for (pos, len, tok, kind) in edits {
            let a = floor(&text, pos % (text.len() + 1));
            let b = floor(&text, a + len);
            match kind {
                0 => text.replace_range(a..b, ""),
                1 => text.insert_str(a, TOKENS[tok]),
                _ => text.replace_range(a..b, TOKENS[tok]),
            }
        }
        run(&text);
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    for text in [
        format!(
            "constant c = {}1{};",
            "(".repeat(100_000),
            ")".repeat(100_000)
        ),
        format!("constant c = 2{};", "^2".repeat(100_000)),
        format!("constant c = {}1;", "- ".repeat(100_000)),
        format!("constant c = {}1 > 0;", "not ".repeat(100_000)),
        format!("constant c = 0{};", " + 1".repeat(12_000)),
        format!("constant c = {}0;", "if 1 > 0 then 1 else ".repeat(600)),
        format!("constant c = {}0;", "if 1 > 0 then 1 else ".repeat(5_000)),
        format!(
            "constant c = {}1{};",
            "sqrt(".repeat(10_000),
            ")".repeat(10_000)
        ),
        format!(
            "model m {{ state x: m; let a0 = x; {} equation der(x) = a4999 / 1 s; }}",
            (1..5_000)
                .map(|i| format!("let a{i} = a{} + 1 m;", i - 1))
                .collect::<String>()
        ),
    ] {
        let c = vdm_dsl::check_source("deep.vdm", &text, &[]);
        assert!(c.has_errors());
    }
}
