//! The subcommands of `vdm`, one file each.

pub mod bench;
pub mod check;
pub mod compare;
pub mod compile;
pub mod plot;
pub mod solve;
