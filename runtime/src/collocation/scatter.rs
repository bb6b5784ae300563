//! The sparsity patterns of a transcription's Jacobian and Hessian and the
//! index maps that scatter the model's local entries (and the scheme's,
//! track's and objective's own terms) into their slots.

use rustc_hash::FxHashMap;

use super::error::OcpError;
use super::transcribe::{Sc, Transcription, Work};

/// A slot or a model-local index as 32 bits, or an error for a problem
/// beyond them.
fn idx32(v: usize) -> Result<u32, OcpError> {
    u32::try_from(v).map_err(|_| {
        OcpError::BadModel(format!(
            "index {v} of the transcribed NLP does not fit 32 bits"
        ))
    })
}

/// Assigns one slot per distinct `(row, col)`, in order of first use.
struct Slots {
    map: FxHashMap<(usize, usize), usize>,
    pat: Vec<(usize, usize)>,
}

impl Slots {
    fn with_capacity(n: usize) -> Slots {
        Slots {
            map: FxHashMap::with_capacity_and_hasher(n, Default::default()),
            pat: Vec::with_capacity(n),
        }
    }
    fn get(&mut self, r: usize, c: usize) -> usize {
        let n = self.pat.len();
        let s = *self.map.entry((r, c)).or_insert(n);
        if s == n {
            self.pat.push((r, c));
        }
        s
    }
    fn lower(&mut self, a: usize, b: usize) -> usize {
        self.get(a.max(b), a.min(b))
    }
}

impl Transcription<'_> {
    /// The map from `v` entries of every point to NLP columns, and every scatter map.
    /// The model's inputs at every point as combinations of the NLP's
    /// variables (`v_columns`), what [`Transcription::point_v`] reads.
    pub(super) fn input_map(&mut self) {
        let lay = &self.layout;
        let (n_x, n_v) = (lay.n_x, lay.n_v);
        self.v_columns_start.clear();
        self.v_columns.clear();
        self.v_columns_start.push(0);
        for p in 0..lay.n_pt {
            for i in 0..n_v {
                if i < n_x {
                    self.v_columns.push((lay.xdot(p, i), 1.0));
                } else if i < 2 * n_x {
                    let s = i - n_x;
                    self.v_columns
                        .extend(self.grid.pt_x[p].iter().map(|&(sn, c)| (lay.x(sn, s), c)));
                } else if i < 2 * n_x + lay.n_z {
                    self.v_columns.push((lay.z(p, i - 2 * n_x), 1.0));
                } else if let Some(f) = lay.free_u[i - 2 * n_x - lay.n_z] {
                    self.v_columns
                        .extend(self.grid.pt_u[p].iter().map(|&(cp, a)| (lay.u(cp, f), a)));
                }
                self.v_columns_start.push(self.v_columns.len());
            }
        }
    }

    pub(super) fn build_maps(&mut self) -> Result<(), OcpError> {
        let info = self.model.info();
        let lay = self.layout.clone();
        let (n_x, n_v) = (lay.n_x, lay.n_v);
        let mjp = self.model.jacobian_pattern();
        let mhp = self.model.hessian_pattern();
        for &(r, c) in mjp {
            if r as usize >= lay.n_rows || c as usize >= n_v {
                return Err(OcpError::BadModel(format!(
                    "Jacobian pattern entry ({r}, {c}) out of range"
                )));
            }
        }
        for &(r, c) in mhp {
            if r as usize >= n_v || c > r {
                return Err(OcpError::BadModel(format!(
                    "Hessian pattern entry ({r}, {c}) not in the lower triangle"
                )));
            }
        }
        self.input_map();
        let vm = |p: usize, i: usize| {
            &self.v_columns
                [self.v_columns_start[p * n_v + i]..self.v_columns_start[p * n_v + i + 1]]
        };
        let obj0 = info.obj_range().start;
        // About one slot per model entry and point (the shared node
        // states merge some): sized up front, no rehashing.
        let mut js = Slots::with_capacity(lay.n_pt * mjp.len());
        let mut hs = Slots::with_capacity(lay.n_pt * mhp.len());
        let mut jm = Vec::new();
        let mut jm_start = vec![0];
        let mut hm = Vec::new();
        let mut hm_start = vec![0];
        let mut gl = Vec::new();
        let mut gl_slot = Vec::new();
        let mut gl_start = vec![0];
        for p in 0..lay.n_pt {
            for (e, &(r, c)) in mjp.iter().enumerate() {
                let (r, c) = (r as usize, c as usize);
                for &(g, a) in vm(p, c) {
                    if r < lay.n_mc {
                        jm.push(Sc {
                            slot: idx32(js.get(lay.point_row(p) + r, g))?,
                            src: idx32(e)?,
                            coeff: a,
                        });
                    } else if r >= obj0 && self.integral_weights[r - obj0] != 0.0 {
                        gl.push((g, e, a * self.integral_weights[r - obj0]));
                        if let Some(ti) = lay.t_idx {
                            gl_slot.push(hs.lower(ti, g));
                        }
                    }
                }
            }
            jm_start.push(jm.len());
            gl_start.push(gl.len());
            for (e, &(i, j)) in mhp.iter().enumerate() {
                let (i, j) = (i as usize, j as usize);
                for &(gi, ai) in vm(p, i) {
                    for &(gj, aj) in vm(p, j) {
                        let coeff = if i == j {
                            if gi < gj {
                                continue;
                            }
                            ai * aj
                        } else if gi == gj {
                            2.0 * ai * aj
                        } else {
                            ai * aj
                        };
                        hm.push(Sc {
                            slot: idx32(hs.lower(gi, gj))?,
                            src: idx32(e)?,
                            coeff,
                        });
                    }
                }
            }
            hm_start.push(hm.len());
        }
        for (ri, rel) in self.grid.relations.iter().enumerate() {
            for i in 0..n_x {
                let row = lay.rel_row(ri, i);
                for &(sn, c) in &rel.x {
                    self.jac_constants.push((js.get(row, lay.x(sn, i)), c));
                }
                for &(pt, d) in &rel.xdot {
                    let col = lay.xdot(pt, i);
                    self.jac_step_terms.push((js.get(row, col), d));
                    if let Some(ti) = lay.t_idx {
                        self.jac_final_time_terms.push((js.get(row, ti), col, d));
                        self.hess_final_time_terms.push((hs.lower(ti, col), row, d));
                    }
                }
            }
        }
        if let Some(tm) = self.track.as_mut() {
            for sn in 0..lay.n_sn {
                let (rx, ry) = lay.track_rows(sn);
                let (Some(s), Some(w)) = (lay.s(sn), lay.w(sn)) else {
                    continue;
                };
                self.jac_constants.push((js.get(rx, lay.x(sn, tm.xi)), 1.0));
                self.jac_constants.push((js.get(ry, lay.x(sn, tm.yi)), 1.0));
                tm.jac
                    .push([js.get(rx, s), js.get(rx, w), js.get(ry, s), js.get(ry, w)]);
                tm.hess.push([hs.lower(s, s), hs.lower(w, s)]);
            }
        }
        for (b, &g) in self.boundary_vars.iter().enumerate() {
            self.jac_constants.push((js.get(lay.bc_off + b, g), 1.0));
        }
        let per_off = lay.bc_off + self.boundary_vars.len();
        for (q, &(first, last)) in self.periodic.iter().enumerate() {
            self.jac_constants.push((js.get(per_off + q, last), 1.0));
            self.jac_constants.push((js.get(per_off + q, first), -1.0));
        }
        for r in &mut self.time_rates {
            for p in &mut r.pairs {
                let ([c0, c1], [(t0, _), (t1, _)]) = (p.c, p.t);
                p.cc = [hs.lower(c0, c0), hs.lower(c1, c1), hs.lower(c1, c0)];
                p.ct = [
                    hs.lower(c0, t0),
                    hs.lower(c0, t1),
                    hs.lower(c1, t0),
                    hs.lower(c1, t1),
                ];
                p.tt = [hs.lower(t0, t0), hs.lower(t1, t1), hs.lower(t1, t0)];
            }
        }
        for rate in &mut self.rates {
            let k = rate.cols.len();
            rate.diag = rate.cols.iter().map(|&c| hs.lower(c, c)).collect();
            rate.off = (0..k.saturating_sub(1))
                .map(|q| hs.lower(rate.cols[q + 1], rate.cols[q]))
                .collect();
            if let Some(ti) = lay.t_idx {
                rate.tcol = rate.cols.iter().map(|&c| hs.lower(ti, c)).collect();
                rate.tt = Some(hs.lower(ti, ti));
            }
        }
        self.jac_pattern = js.pat;
        self.hess_pattern = hs.pat;
        (
            self.model_jac_scatter,
            self.model_jac_scatter_start,
            self.model_hess_scatter,
            self.model_hess_scatter_start,
        ) = (jm, jm_start, hm, hm_start);
        (
            self.lagrange_grad,
            self.lagrange_time_hess_slots,
            self.lagrange_grad_start,
        ) = (gl, gl_slot, gl_start);
        self.work = Work {
            v: vec![0.0; lay.n_pt * n_v],
            res: vec![0.0; lay.n_pt * lay.n_rows],
            jac: vec![0.0; lay.n_pt * mjp.len()],
            hess: vec![0.0; mhp.len()],
            lam: vec![0.0; lay.n_rows],
            last_x: vec![f64::NAN; lay.n],
            have_res: false,
            have_jac: false,
        };
        Ok(())
    }
}
