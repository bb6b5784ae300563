//! Solutions: trajectories, JSON and CSV (placeholder).
