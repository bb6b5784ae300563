//! The derivatives a model compiles to, as text for snapshot tests (insta,
//! or any text diff): every Jacobian and Hessian entry, with respect to the
//! variables and to the parameters, labelled with its row, variable or
//! parameter, then their expressions with shared subexpressions bound once
//! (`print::with_bindings`). A crate snapshots its own models
//! with one call:
//!
//! ```no_run
//! let text = vdm_codegen::snapshot::derivatives("models/car.vdm", "car").unwrap();
//! // insta::assert_snapshot!("car_derivatives", text);
//! ```
//!
//! A snapshot records what the compiler emits; it is not the proof that
//! the derivatives are right (that is a finite-difference check).

use std::path::Path;

use crate::build::BuildError;
use crate::ir::CompiledIr;
use crate::lower;
use crate::print::with_bindings;

/// The Jacobian entries of `c`: `[k] = d(row)/d(var)` for each, then the
/// expressions.
pub fn jacobian(c: &CompiledIr) -> String {
    labelled(c, Kind::Jacobian)
}

/// The Hessian entries of `c` (lower triangle of the Hessian of the
/// multiplier-weighted rows): `[k] = d(var)/d(var)`, then the expressions.
pub fn hessian(c: &CompiledIr) -> String {
    labelled(c, Kind::Hessian)
}

/// The parameter Jacobian entries of `c`: `[k] = d(row)/d(parameter)`, then
/// the expressions.
pub fn param_jacobian(c: &CompiledIr) -> String {
    labelled(c, Kind::ParamJacobian)
}

/// The mixed Hessian entries of `c` (second derivatives of the
/// multiplier-weighted rows by a variable and a parameter):
/// `[k] = d(var)/d(parameter)`, then the expressions.
pub fn mixed_hessian(c: &CompiledIr) -> String {
    labelled(c, Kind::MixedHessian)
}

/// Which derivatives [`labelled`] prints.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Jacobian,
    Hessian,
    ParamJacobian,
    MixedHessian,
}

fn labelled(c: &CompiledIr, kind: Kind) -> String {
    let entries = match kind {
        Kind::Jacobian => &c.jacobian,
        Kind::Hessian => &c.hessian,
        Kind::ParamJacobian => &c.param_jacobian,
        Kind::MixedHessian => &c.mixed_hessian,
    };
    let roots: Vec<_> = entries.iter().map(|e| e.expr).collect();
    let var = |i: u32| c.names.vars[i as usize].clone();
    let param = |i: u32| c.names.params[i as usize].clone();
    let mut out = String::new();
    for (k, e) in entries.iter().enumerate() {
        let (row, col) = match kind {
            Kind::Jacobian => (c.names.rows[e.row as usize].clone(), var(e.col)),
            Kind::Hessian => (var(e.row), var(e.col)),
            Kind::ParamJacobian => (c.names.rows[e.row as usize].clone(), param(e.col)),
            Kind::MixedHessian => (var(e.row), param(e.col)),
        };
        out += &format!("[{k}] = d({row})/d({col})\n");
    }
    out + "\n" + &with_bindings(&c.dag, &roots, &c.names)
}

/// Model `model` of the `.vdm` file `file` (and its imports), checked,
/// lowered and compiled as `build.rs` does: its sizes, Jacobian and Hessian,
/// parameter Jacobian and mixed Hessian as text.
pub fn derivatives(file: impl AsRef<Path>, model: &str) -> Result<String, BuildError> {
    let file = file.as_ref();
    let checked = vdm_dsl::check_files(&[file.to_path_buf()]);
    let rendered = checked.render();
    let program = match checked.program {
        Some(p) if !checked.has_errors() => p,
        _ => return Err(BuildError::Diagnostics(rendered)),
    };
    let m = program
        .models
        .iter()
        .find(|m| m.name == model)
        .ok_or_else(|| {
            let known: Vec<&str> = program.models.iter().map(|m| m.name.as_str()).collect();
            BuildError::Compile(format!(
                "no model `{model}` in {} (models: {})",
                file.display(),
                known.join(", ")
            ))
        })?;
    let ir = lower::lower(&program, m, None).map_err(|e| BuildError::Compile(e.to_string()))?;
    let c = ir
        .compile()
        .map_err(|e| BuildError::Compile(format!("model `{model}`: {e}")))?;
    let info = &c.info;
    Ok(format!(
        "model {}: {} variables, {} rows, {} parameters; {} Jacobian and {} Hessian entries; \
         {} parameter Jacobian and {} mixed Hessian entries\n\n\
         == Jacobian ==\n{}\n== Hessian ==\n{}\n== Parameter Jacobian ==\n{}\n\
         == Mixed Hessian ==\n{}",
        info.name,
        info.vars.len(),
        info.rows.len(),
        info.params.len(),
        c.jacobian.len(),
        c.hessian.len(),
        c.param_jacobian.len(),
        c.mixed_hessian.len(),
        jacobian(&c),
        hessian(&c),
        param_jacobian(&c),
        mixed_hessian(&c)
    ))
}
