//! The models of `models/*.vdm`, compiled by `build.rs`: a type per model
//! implementing `vdm_model::Model`, and `Models`, the registry that
//! `vdm::solve` looks them up in.
#![allow(missing_docs)]

include!(concat!(env!("OUT_DIR"), "/vdm_models.rs"));
