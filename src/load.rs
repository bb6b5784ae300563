//! A problem of `.vdm` files ready to transcribe: the files checked, the
//! problem's parameter values, its numeric spec on a chosen grid, and its
//! model, compiled when the embedded one matches the file and interpreted
//! otherwise. For tools, benchmarks and tests; `vdm solve` uses the model
//! choice. It reads files and builds values, it solves nothing.

use std::path::Path;

use vdm_codegen::{build::fingerprint, lower, spatial, tape::Tape};
use vdm_dsl::checked::{Independent, Problem, Program};
use vdm_runtime::collocation::{OcpSpec, Scheme};
use vdm_runtime::model::Model;

/// The compiled model of `problem` when it matches the file (unless
/// `interpreted`), else the interpreter; with which of the two it is.
pub fn model_for(
    p: &Program,
    problem: usize,
    interpreted: bool,
) -> Result<(Box<dyn Model>, &'static str), String> {
    let pr = &p.problems[problem];
    let m = &p.models[pr.model];
    let ir = lower::lower(p, m, Some(pr)).map_err(|e| e.to_string())?;
    let ir = match pr.independent {
        Independent::Time => ir,
        Independent::Space => spatial::to_spatial(&ir, &pose(pr)).map_err(|e| e.to_string())?,
    };
    if !interpreted && vdm_models::fingerprint(&ir.name) == Some(fingerprint(&ir)) {
        if let Some(c) = vdm_models::model(&ir.name) {
            return Ok((c, "compiled"));
        }
    }
    let tape = Tape::from_ir(&ir).map_err(|e| format!("model `{}`: {e}", ir.name))?;
    Ok((Box::new(tape), "interpreted"))
}

/// The pose a spatial problem replaces: its track's position states and the heading.
pub fn pose(pr: &Problem) -> spatial::Pose {
    let mut pose = spatial::Pose::default();
    if let Some((_, x, y)) = &pr.track {
        (pose.x, pose.y) = (x.clone(), y.clone());
    }
    pose
}

/// Problem `name` of `file` with its default parameters on `intervals`
/// intervals of `scheme` (the file's own where `None`): its model (compiled
/// when it matches) and spec.
pub fn problem(
    file: &Path,
    name: &str,
    intervals: Option<usize>,
    scheme: Option<Scheme>,
) -> Result<(Box<dyn Model>, OcpSpec), String> {
    let checked = vdm_dsl::check_files(&[file.to_path_buf()]);
    let program = checked
        .program
        .ok_or_else(|| format!("{} does not check", file.display()))?;
    let top = program
        .problems
        .iter()
        .position(|p| p.name == name)
        .ok_or_else(|| format!("no problem `{name}` in {}", file.display()))?;
    let pr = &program.problems[top];
    let params = crate::problem::parameter_values(&program, pr, None)?;
    let spec = crate::problem::ocp_spec(&program, pr, &params, intervals, scheme)?;
    Ok((model_for(&program, top, false)?.0, spec))
}
