//! Interior-point NLP solver.
