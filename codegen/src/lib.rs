//! Symbolic compiler of checked `.vdm` models.
#![warn(missing_docs)]

pub mod build;
pub mod lower;
