//! The thesis's vehicle models, compiled from `models/*.vdm` by `build.rs`
//! into Rust types implementing [`vdm_model::Model`].
//!
//! [`model`] returns a compiled model by name, [`MODELS`] lists them, and
//! [`Models`] is the registry (by name and fingerprint) that a solve looks
//! models up in.
#![warn(missing_docs)]

include!(concat!(env!("OUT_DIR"), "/vdm_models.rs"));
