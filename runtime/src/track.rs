//! Track centre lines (straight and circular pieces, or smoothed curves
//! through surveyed points) and the geometry the track path constraint of the
//! collocation needs: the crate `vdm-track`, re-exported here.

pub use vdm_track::*;
