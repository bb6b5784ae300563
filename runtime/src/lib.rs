//! Runtime of vdm: the contract that compiled and interpreted models implement
//! ([`model`]), the interior-point NLP solver ([`nlp`]), the direct
//! collocation transcription ([`collocation`]), tracks ([`track`]) and
//! solutions ([`solution`]).
//!
//! This crate knows nothing of the `.vdm` language or of the compiler: generated
//! code depends on it, never the other way round.
#![warn(missing_docs)]

pub mod collocation;
pub mod model;
pub mod nlp;
mod records;
pub mod solution;
pub mod track;
