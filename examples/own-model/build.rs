//! Compiles every `.vdm` file of `models/` into `$OUT_DIR/vdm_models.rs`
//! (included by `src/lib.rs`); cargo re-runs this only when one changes.

fn main() {
    vdm_codegen::build::build("models");
}
