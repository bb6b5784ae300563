//! The subcommands of `vdm`, one file each.

pub mod check;
pub mod compile;
pub mod solve;
pub mod compare;
