//! Runtime of vdm: the contract that compiled and interpreted models implement
//! ([`model`]), the interior-point NLP solver ([`nlp`]), and (later) the direct
//! collocation transcription.
//!
//! This crate knows nothing of the `.vdm` language or of the compiler: generated
//! code depends on it, never the other way round.
#![warn(missing_docs)]

pub mod model;
pub mod nlp;
