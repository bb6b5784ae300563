//! Compiles every `.vdm` of this folder into the crate (see `src/lib.rs`).

fn main() {
    vdm_codegen::build::build(".");
}
