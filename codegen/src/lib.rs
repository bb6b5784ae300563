//! Symbolic compiler of checked `.vdm` models.
#![warn(missing_docs)]
