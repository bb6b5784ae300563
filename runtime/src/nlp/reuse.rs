//! The KKT system of one solve, kept for the next solve of the same pattern.
//!
//! A chain of solves often repeats a pattern exactly: a homotopy step (a
//! relaxed problem, then the stated one on the same grid) changes bounds and
//! parameters, not the sparsity. The symbolic analysis (`kkt_pattern.rs`:
//! ordering, index maps, structure of L, workspace) costs several
//! factorisations, so [`KktReuse`] keeps the last solve's system with the
//! pattern it was built for, and hands it to the next solve only when that
//! solve's pattern is identical (compared entry by entry, never hashed). The
//! system is reset to its fresh state first, so a reused analysis gives the
//! very iterates a new one would. This module only compares patterns and
//! moves the system; it does not touch its values.

use super::formulation::Nlp;
use super::kkt::KktSystem;

/// What a KKT system was built for: dimensions, the Jacobian and Hessian
/// patterns of the internal form, and which variables have a bound.
#[derive(PartialEq)]
pub(crate) struct KktKey {
    n: usize,
    m: usize,
    jac: (Vec<u32>, Vec<u32>),
    hess: (Vec<u32>, Vec<u32>),
    bounded: Vec<bool>,
}

impl KktKey {
    /// The key of `nlp`'s KKT system; `None` if an index does not fit in 32
    /// bits (then the system is not kept).
    pub(crate) fn of(nlp: &dyn Nlp) -> Option<KktKey> {
        let small = |v: &[usize]| -> Option<Vec<u32>> {
            v.iter().map(|&i| u32::try_from(i).ok()).collect()
        };
        let (jr, jc) = nlp.jac_pattern();
        let (hr, hc) = nlp.hess_pattern();
        let bounded = nlp
            .lower()
            .iter()
            .zip(nlp.upper())
            .map(|(l, u)| l.is_finite() || u.is_finite())
            .collect();
        Some(KktKey {
            n: nlp.n(),
            m: nlp.m(),
            jac: (small(jr)?, small(jc)?),
            hess: (small(hr)?, small(hc)?),
            bounded,
        })
    }
}

/// The KKT system of the last solve and its key (see the module docs);
/// pass the same value to consecutive [`solve_reusing`](super::solve_reusing)
/// calls.
#[derive(Default)]
pub struct KktReuse {
    kept: Option<(KktKey, KktSystem)>,
    hits: usize,
}

impl KktReuse {
    /// Nothing kept yet.
    pub fn new() -> KktReuse {
        KktReuse::default()
    }

    /// How many solves started from a kept system.
    pub fn hits(&self) -> usize {
        self.hits
    }

    /// The kept system, reset, if it was built for `key`.
    pub(crate) fn take(&mut self, key: &KktKey) -> Option<KktSystem> {
        match self.kept.take() {
            Some((k, mut kkt)) if k == *key => {
                kkt.reset();
                self.hits += 1;
                Some(kkt)
            }
            _ => None,
        }
    }

    /// As [`KktReuse::take`] without counting a hit: for a factorisation
    /// outside a solve (`KktAt`), which gives the system back.
    pub(crate) fn lend(&mut self, key: &KktKey) -> Option<KktSystem> {
        match self.kept.take() {
            Some((k, mut kkt)) if k == *key => {
                kkt.reset();
                Some(kkt)
            }
            other => {
                self.kept = other;
                None
            }
        }
    }

    /// Keeps `kkt`, built for `key`, for the next solve.
    pub(crate) fn keep(&mut self, key: KktKey, kkt: KktSystem) {
        self.kept = Some((key, kkt));
    }
}
