//! Direct collocation of implicit DAEs (placeholder).
