//! The emitted Rust: it parses, its runtime path is configurable, and the files
//! under `tests/generated/` (compiled by `tests/compiled.rs`) are what the
//! emitter produces now: `models.rs` with locals and the parameter derivatives
//! split into parts of at most [`PART_LIMIT`] nodes, `models_flat.rs` over
//! temporaries arrays, unsplit. Run with `VDM_REGENERATE=1` to rewrite them.

mod common;

use vdm_codegen::emit::{emit, emit_models, EmitError, EmitOptions};
use vdm_codegen::ir::CompiledIr;

/// The models of `tests/generated/`: the test models, one whose name would
/// clash, and the models of `tests/fixtures/untaken.vdm` (which
/// `tests/nonsmooth.rs` of the workspace solves compiled).
fn models() -> Vec<CompiledIr> {
    let mut clashing = common::small();
    clashing.name = "model".into();
    [
        common::tyre(),
        common::small(),
        common::all_ops(),
        clashing,
        common::param_ops(),
        common::untaken(),
    ]
    .into_iter()
    .chain(common::untaken_fixture_models())
    .map(|m| m.compile().expect("valid model"))
    .collect()
}

/// The part limit of `models.rs`: small, so that the compiled tests run split functions.
const PART_LIMIT: usize = 40;

fn check_generated(file: &str, opts: &EmitOptions) {
    let models = models();
    let refs: Vec<&CompiledIr> = models.iter().collect();
    let code = emit_models(&refs, opts).expect("emits");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/generated")
        .join(file);
    if std::env::var_os("VDM_REGENERATE").is_some() {
        std::fs::write(&path, &code).expect("writes the generated file");
    }
    let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        on_disk == code,
        "{} is stale: run the tests with VDM_REGENERATE=1",
        path.display()
    );
}

#[test]
fn generated_models_are_up_to_date() {
    check_generated(
        "models.rs",
        &EmitOptions {
            part_limit: PART_LIMIT,
            ..EmitOptions::default()
        },
    );
}

#[test]
fn generated_flat_models_are_up_to_date() {
    check_generated(
        "models_flat.rs",
        &EmitOptions {
            locals_limit: 0,
            part_limit: usize::MAX,
            ..EmitOptions::default()
        },
    );
}

#[test]
fn large_parameter_derivatives_are_split_into_parts() {
    let m = common::param_ops().compile().unwrap();
    let n = m.schedules.mixed_hessian.len();
    assert!(n > PART_LIMIT, "param_ops is big enough to split");
    let opts = EmitOptions {
        part_limit: PART_LIMIT,
        ..EmitOptions::default()
    };
    let code = emit(&m, &opts).unwrap();
    syn::parse_file(&code).unwrap();
    assert!(code.contains("fn mixed_hessian_part_0(") && code.contains("fn mixed_hessian_part_1("));
    assert!(code.contains("Self::mixed_hessian_part_1(v, p, lambda, out);"));
    assert!(
        !code.contains("fn residual_part_0("),
        "only the parameter derivatives split"
    );
    let whole = emit(&m, &EmitOptions::default()).unwrap();
    assert!(!whole.contains("_part_0("));
}

#[test]
fn emitted_code_parses() {
    for m in models() {
        for limit in [0, 4000] {
            let code = emit(
                &m,
                &EmitOptions {
                    locals_limit: limit,
                    ..EmitOptions::default()
                },
            )
            .unwrap();
            syn::parse_file(&code).unwrap_or_else(|e| panic!("{}: {e}", m.info.name));
            assert!(code.contains("impl Model for"));
        }
    }
}

#[test]
fn model_path_is_configurable() {
    let m = common::small().compile().unwrap();
    let code = emit(
        &m,
        &EmitOptions {
            model_path: "crate::rt".into(),
            ..EmitOptions::default()
        },
    )
    .unwrap();
    assert!(code.contains("use crate::rt::{"));
    assert!(!code.contains("vdm_model"));
    let bad = emit(
        &m,
        &EmitOptions {
            model_path: "not a path".into(),
            ..EmitOptions::default()
        },
    );
    assert_eq!(bad, Err(EmitError::BadModelPath("not a path".into())));
}

#[test]
fn hot_paths_have_no_slice_indexing_or_allocation() {
    let m = common::tyre().compile().unwrap();
    let code = emit(&m, &EmitOptions::default()).unwrap();
    for forbidden in [
        "vec!",
        "Vec::",
        "Box::",
        ".unwrap()",
        ".expect(",
        "panic!",
        "[..",
        "get_unchecked",
    ] {
        assert!(
            !code.contains(forbidden),
            "emitted code contains {forbidden}"
        );
    }
}

#[test]
fn two_models_with_one_name_get_distinct_types() {
    let a = common::small().compile().unwrap();
    let code = emit_models(&[&a, &a], &EmitOptions::default()).unwrap();
    syn::parse_file(&code).unwrap();
    assert!(code.contains("pub struct Small;") && code.contains("pub struct Small2;"));
}

#[test]
fn model_names_that_would_clash_are_renamed() {
    use vdm_codegen::emit::type_name;
    assert_eq!(type_name("single_track_mf"), "SingleTrackMf");
    assert_eq!(type_name("model"), "ModelModel");
    assert_eq!(type_name("option"), "OptionModel");
    let mut ir = common::small();
    ir.name = "std".into();
    let mut ir2 = common::small();
    ir2.name = "model".into();
    let (a, b) = (ir.compile().unwrap(), ir2.compile().unwrap());
    let code = emit_models(&[&a, &b], &EmitOptions::default()).unwrap();
    syn::parse_file(&code).unwrap();
    assert!(code.contains("pub mod std_2 {") && code.contains("pub struct ModelModel;"));
}
