//! The `.vdm` equation language.
#![warn(missing_docs)]
