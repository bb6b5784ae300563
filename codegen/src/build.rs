//! Helpers for users' build.rs: compile every .vdm of a folder into OUT_DIR.
