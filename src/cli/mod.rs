//! The subcommands of `vdm`, one file each.

pub mod bench;
pub mod check;
pub mod compare;
pub mod compile;
pub mod interrupt;
pub mod memory;
pub mod output;
pub mod plot;
pub mod sensitivity;
pub mod solve;
pub mod sweep;
