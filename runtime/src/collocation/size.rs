//! The size of a transcription before it is built, and the memory its
//! solve needs: a grid of a million intervals must be refused before it
//! allocates, not killed by the kernel. The NLP grows linearly in the
//! intervals (the same variables and rows per interval, plus the boundary
//! rows and the final time), so two tiny transcriptions give its size at
//! any N. The memory per KKT row is measured (docs/performance.md,
//! "Memory"); this module allocates nothing that grows with N.

use crate::model::Model;

use super::error::OcpError;
use super::spec::OcpSpec;
use super::transcribe::Transcription;

/// Peak resident memory of a solve per row of its KKT system (variables
/// plus constraints): the measured 1.66 KB of corner90_lsd between 800
/// and 3200 intervals, with a margin.
pub const BYTES_PER_KKT_ROW: u64 = 2048;

/// Memory of a solve beyond its KKT system: the program, the models, the
/// buffers of the result.
pub const BASE_BYTES: u64 = 32 << 20;

/// Variables and constraints of the transcription of `spec` on `model`,
/// from its layout on 2 and 4 intervals.
pub fn nlp_size(model: &dyn Model, spec: &OcpSpec) -> Result<(usize, usize), OcpError> {
    let at = |n: usize| -> Result<(usize, usize), OcpError> {
        let mut s = spec.clone();
        s.intervals = n;
        s.mesh = None;
        let t = Transcription::bounded(model, &s)?;
        Ok((t.layout.n, t.g_lower.len()))
    };
    let (a, b) = (at(2)?, at(4)?);
    // x(N) = x0 + per * N, from x(2) and x(4); saturating, since a size
    // past usize is refused as too large anyway.
    let grow = |x2: usize, x4: usize| -> usize {
        let per = ((x4 - x2) / 2) as u128;
        let x0 = x2 as u128 - 2 * per;
        usize::try_from(x0 + per * spec.intervals as u128).unwrap_or(usize::MAX)
    };
    Ok((grow(a.0, b.0), grow(a.1, b.1)))
}

/// The peak memory a solve of `spec` on `model` is expected to need, in bytes.
pub fn memory_estimate(model: &dyn Model, spec: &OcpSpec) -> Result<u64, OcpError> {
    let (n, m) = nlp_size(model, spec)?;
    Ok(BASE_BYTES
        .saturating_add(BYTES_PER_KKT_ROW.saturating_mul((n as u64).saturating_add(m as u64))))
}
