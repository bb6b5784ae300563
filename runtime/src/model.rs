//! The model contract (crate `vdm-model`), re-exported: what generated and
//! interpreted models implement and the solver evaluates.

pub use vdm_model::*;
