//! The thesis's vehicle models, compiled from `models/*.vdm`.
#![warn(missing_docs)]
