//! The facade of vdm: what the command line needs beyond the crates
//! (`vdm-dsl`, `vdm-codegen`, `vdm-runtime`, `vdm-models`), usable from tests
//! and other tools.
#![warn(missing_docs)]

pub mod load;
pub mod params;
pub mod problem;
pub mod spatial;
