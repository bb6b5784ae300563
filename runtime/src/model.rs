//! The contract between generated (or interpreted) model code and the runtime.
