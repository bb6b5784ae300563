//! Symbolic compiler of checked `.vdm` models.
//!
//! Data flow: the front end lowers a checked model into a [`ir::ModelIr`] (an
//! expression [`dag::Dag`] plus metadata); [`ir::ModelIr::compile`] differentiates
//! it ([`forward`], with the rules of [`diff`]), finds the exact sparsity
//! ([`sparsity`]) and schedules the evaluation ([`schedule`]); the result is
//! either emitted as Rust source ([`emit`]) or interpreted ([`tape`]). Both implement `vdm_model::Model`.
#![warn(missing_docs)]

pub mod build;
pub mod dag;
pub mod diff;
pub mod emit;
pub mod forward;
mod fuse;
mod interp;
pub mod ir;
pub mod lower;
mod meta;
pub mod namer;
pub mod ops;
mod order;
pub mod print;
mod program;
pub mod schedule;
pub mod simplify;
pub mod snapshot;
pub mod sparsity;
pub mod spatial;
pub mod tape;
