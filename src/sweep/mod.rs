//! Setup studies: one problem solved at many parameter values.
//!
//! A [`Study`] ([`study`]) lists its points in neighbour order
//! ([`design`]). First its root, the point nearest the centre of the
//! design, is solved: from the problem with its own parameter values,
//! solved through its chain (kinematic guess, relaxed complementarity, the
//! stated problem), or through the chain at the root's values when that
//! does not solve. The points are cut into segments
//! of `segment` consecutive points; each point of a segment is solved from
//! the nearest of the root and the segment's solved points, with its
//! solution and multipliers, on the final grid alone: the first from the
//! root, the others from the point before them, one step away. A warm start
//! that fails is solved again through the chain (so is every point when the
//! root does not solve). Segments are independent, so they run in parallel
//! (rayon), and shards of a study are contiguous runs of segments that each
//! solve the root for themselves: the result of a point is the same
//! whatever the number of threads or shards.
//!
//! With `warm_start = false` every point is solved through the chain, as
//! `vdm solve` would solve it alone.
//!
//! Why a root rather than a chain per segment: on corner90_lsd over car
//! mass and gear ratio (studies/corner90_mass_gear.toml, 8 x 8 points in 8
//! segments) the chain took 805 iterations a segment on average (its
//! kinematic first step fails off the nominal mass, and the relaxed step
//! recovers slowly), the warm starts 10.7.
//!
//! The results go to a [`Store`] as each point finishes (the command line's
//! is a folder of files), and a point the store already has is not solved
//! again: an interrupted study resumes where it stopped. This module solves
//! and reports; it writes no file itself.

pub mod design;
mod param_file;
pub mod study;

use std::ops::Range;
use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};
use vdm_dsl::checked::Program;
use vdm_model::Registry;
use vdm_runtime::solution::{OcpSolution, SolveStatus};

use crate::chain::{self, KktCache, Options, Silent, Warm};
use crate::Error;

pub use design::Design;
pub use study::{Study, Swept};

/// How a point was solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointStart {
    /// Through the problem's chain, from its own guess.
    Chain,
    /// From the solution and multipliers of the solved point `from`.
    Neighbour,
    /// From the solution of the solved point `from`, without its
    /// multipliers (a resumed study: the store keeps solutions only).
    NeighbourSolution,
    /// Through the chain, after the start from `from` failed.
    ChainAfterNeighbour,
    /// The root through the chain at its own values, after its start from
    /// the problem with its own parameter values ([`PointStart::Nominal`])
    /// failed.
    ChainAfterNominal,
    /// The root, from the solution and multipliers of the problem with its
    /// own parameter values (solved through the chain first; its
    /// iterations are counted in the root's).
    Nominal,
}

impl PointStart {
    /// The name in tables.
    pub fn name(self) -> &'static str {
        match self {
            PointStart::Chain => "chain",
            PointStart::Neighbour => "neighbour",
            PointStart::NeighbourSolution => "neighbour_solution",
            PointStart::ChainAfterNeighbour => "chain_after_neighbour",
            PointStart::ChainAfterNominal => "chain_after_nominal",
            PointStart::Nominal => "nominal",
        }
    }
}

/// The result of one point: a row of the study's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Its index in the study's neighbour order.
    pub point: usize,
    /// The study's parameter values (SI), in the study's order.
    pub values: Vec<f64>,
    /// How the solve ended (`not_solved` when it could not start:
    /// `message` says why).
    pub status: SolveStatus,
    /// The final time T (s).
    #[serde(deserialize_with = "vdm_runtime::solution::f64_or_nan")]
    pub final_time: f64,
    /// The objective J.
    #[serde(deserialize_with = "vdm_runtime::solution::f64_or_nan")]
    pub objective: f64,
    /// Iterations of every solve of the point (a failed warm start's too).
    pub iterations: usize,
    /// Wall-clock seconds of the point.
    pub seconds: f64,
    /// How it was started.
    pub start: PointStart,
    /// The point it started from, if any.
    pub from: Option<usize>,
    /// dJ*/dp of every parameter of the model, in [`Report::keys`]'s
    /// order (empty unless the study asks for sensitivities; NaN, null in
    /// JSON, when the point's solve did not end solved or acceptable:
    /// derivatives at a point that is not an optimum mean nothing).
    #[serde(deserialize_with = "vdm_runtime::solution::f64s_or_nan")]
    pub sensitivities: Vec<f64>,
    /// dT*/dp of every parameter of the model, in the same order (empty
    /// when the study has no sensitivities or the problem's T is fixed;
    /// NaN, as `sensitivities`, when the point did not solve).
    #[serde(default, deserialize_with = "vdm_runtime::solution::f64s_or_nan")]
    pub final_time_sensitivities: Vec<f64>,
    /// Why the point could not be solved at all, or why it has no
    /// sensitivities.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
}

/// A deterministic slice of a study: `index` of `count`, from 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This slice, 1 ..= count.
    pub index: usize,
    /// The number of slices.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// `i/n` with 1 <= i <= n.
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not a shard: expected i/n with 1 <= i <= n, e.g. 2/8");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The segments of a study: runs of `segment` consecutive points.
pub fn segments(study: &Study) -> Vec<Range<usize>> {
    let n = study.points.len();
    (0..n)
        .step_by(study.segment)
        .map(|a| a..(a + study.segment).min(n))
        .collect()
}

/// The segments of `shard`: the `index`-th of `count` contiguous runs of
/// segments as equal as they can be (a shard may be empty when there are
/// more shards than segments).
pub fn shard_segments(study: &Study, shard: Option<Shard>) -> Vec<Range<usize>> {
    let all = segments(study);
    let Some(s) = shard else {
        return all;
    };
    let n = all.len();
    let a = (s.index - 1) * n / s.count;
    let b = s.index * n / s.count;
    all[a..b].to_vec()
}

/// Where a study keeps its results as they come.
pub trait Store: Sync {
    /// The row of `point`, if it was solved before.
    fn done(&self, point: usize) -> Option<Row>;
    /// The solution of `point`, if it was solved before and kept.
    fn solution(&self, point: usize) -> Option<OcpSolution>;
    /// Keeps the result of a point.
    fn save(&self, row: &Row, solution: Option<&OcpSolution>) -> Result<(), String>;
}

/// How to run a study.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The options of every point's chain (settings, the stop flag,
    /// interpreter, solver); the study's grid, scheme, parameter file,
    /// values and sensitivities replace theirs.
    pub chain: Options,
    /// Threads: segments solved at once.
    pub threads: usize,
    /// Only this slice of the study.
    pub shard: Option<Shard>,
}

/// What a run of a study did.
#[derive(Clone, Debug)]
pub struct Report {
    /// The rows of the points run or found in the store, in point order.
    pub rows: Vec<Row>,
    /// The points of this run (its shard's, or all).
    pub points: Vec<usize>,
    /// Points skipped because the store had them.
    pub reused: usize,
    /// The stop flag ended the run before every point was solved.
    pub interrupted: bool,
    /// The keys of the sensitivities' columns (the model's parameters).
    pub keys: Vec<String>,
}

/// Runs `study` (checked against `program`) with models from `registry`,
/// saving each point to `store` and calling `progress` with each new row.
pub fn run(
    study: &Study,
    program: &Program,
    registry: &(dyn Registry + Sync),
    opts: &SweepOptions,
    store: &dyn Store,
    progress: &(dyn Fn(&Row) + Sync),
) -> Result<Report, Error> {
    let top = crate::load::find_problem(program, &study.problem, &study.file)?;
    check_memory(study, program, registry, opts.chain.max_memory)?;
    let model = &program.models[program.problems[top].model];
    let keys: Vec<String> = model.params.iter().map(|p| p.key.clone()).collect();
    let segs = shard_segments(study, opts.shard);
    let base = Options {
        nodes: study.intervals,
        scheme: study.scheme,
        params: study.params.clone(),
        params_text: study.params_text.clone(),
        sensitivities: study.sensitivities,
        guess: None,
        warm: None,
        values: Vec::new(),
        ..opts.chain.clone()
    };
    let ctx = Context {
        study,
        program,
        top,
        registry,
        base,
        store,
        progress,
        keys: &keys,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.max(1))
        .build()
        .map_err(|e| Error::Study {
            rendered: format!("cannot start {} threads: {e}", opts.threads),
        })?;
    let mine: Vec<usize> = segs.iter().flat_map(|s| s.clone()).collect();
    let root = if study.warm_start && mine.iter().any(|&p| store.done(p).is_none()) {
        ctx.root(&mine)?
    } else {
        None
    };
    // A root that did not solve is not a seed, but its row is this run's
    // when it saved it: the segments find it in the store, not as reused.
    let (root, fresh) = match root {
        Some(r) => (r.root, r.saved.then_some(r.point)),
        None => (None, None),
    };
    let results: Vec<Result<(Vec<Row>, usize), Error>> = pool.install(|| {
        use rayon::prelude::*;
        segs.par_iter()
            .map(|seg| ctx.segment(seg.clone(), root.as_ref(), fresh))
            .collect()
    });
    let mut rows = Vec::new();
    let mut reused = 0;
    for r in results {
        let (mut r, k) = r?;
        rows.append(&mut r);
        reused += k;
    }
    rows.sort_by_key(|r| r.point);
    let interrupted = rows.len() < mine.len();
    Ok(Report {
        rows,
        points: mine,
        reused,
        interrupted,
        keys,
    })
}

/// What every segment shares.
struct Context<'a> {
    study: &'a Study,
    program: &'a Program,
    top: usize,
    registry: &'a (dyn Registry + Sync),
    base: Options,
    store: &'a dyn Store,
    progress: &'a (dyn Fn(&Row) + Sync),
    keys: &'a [String],
}

/// The study's root: the point nearest the centre of the design, solved
/// through the chain before the segments, each of which starts from it.
struct Root {
    point: usize,
    /// Its row: the store's when it had one, else this run's.
    row: Row,
    /// Whether the store had it before this run.
    stored: bool,
    warm: Arc<Warm>,
}

/// What solving the root did: the root, when it solved, and whether this
/// run saved its row.
struct RootRun {
    /// The root's point.
    point: usize,
    /// The root, when it solved.
    root: Option<Root>,
    /// Whether its row was saved by this run (new, and one of the run's).
    saved: bool,
}

/// A solved point of a segment, to start others from.
enum Seed {
    /// Solved in this run: solution and multipliers.
    Warm(Arc<Warm>),
    /// Found in the store: the solution alone (boxed: its trajectories
    /// make it several times the size of the other variant).
    Solution(Box<OcpSolution>),
}

impl Context<'_> {
    fn stopped(&self) -> bool {
        self.base
            .settings
            .stop
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst))
    }

    /// Solves the study's root (the point nearest the centre of the design,
    /// the lowest index of equally near ones) from the problem with its own
    /// parameter values ([`Context::nominal`]), or through the chain when
    /// that does not solve, and saves it when it is one of `mine` and new;
    /// `None` when it does not solve (the segments then start through the
    /// chain; the row is saved all the same).
    fn root(&self, mine: &[usize]) -> Result<Option<RootRun>, Error> {
        let study = self.study;
        let n = study.parameters.len();
        let centre: Vec<f64> = (0..n)
            .map(|k| {
                let v = &study.parameters[k].values;
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                0.5 * (lo + hi)
            })
            .collect();
        let point = (0..study.points.len())
            .min_by(|&a, &b| {
                let d = |i: usize| design::distance2(&study.points[i], &centre, &study.parameters);
                d(a).total_cmp(&d(b))
            })
            .expect("a study has points");
        let t0 = Instant::now();
        let kkt = KktCache::default();
        let (row, solution, warm) = match self.nominal(&kkt) {
            Some((w, iterations)) => self.point_from(point, Some((None, &w)), iterations, t0, &kkt),
            None => self.point(point, &[], &kkt),
        };
        if row.status == SolveStatus::Interrupted {
            return Ok(None);
        }
        let stored = self.store.done(point);
        let saved = mine.contains(&point) && stored.is_none();
        if saved {
            self.store
                .save(&row, solution.as_ref())
                .map_err(|rendered| Error::Study { rendered })?;
            (self.progress)(&row);
        }
        let root = match (row.status.is_success(), warm) {
            (true, Some(w)) => Some(Root {
                point,
                stored: stored.is_some(),
                row: stored.unwrap_or(row),
                warm: Arc::new(w),
            }),
            _ => None,
        };
        Ok(Some(RootRun { point, root, saved }))
    }

    /// The problem with its own parameter values (the study's none),
    /// solved through the chain, as the root's start: the chain's guesses
    /// and steps are made for those values, and off them its first step
    /// can fail (corner90_lsd's kinematic step at 277 or 283 kg, the centre
    /// of studies/corner90_mass_gear.toml: 725 iterations through the chain
    /// there against 160 at the fsae.toml mass). Its solution and
    /// multipliers and its iterations; `None` when it does not solve.
    fn nominal(&self, kkt: &KktCache) -> Option<(Seed, usize)> {
        let opts = Options {
            sensitivities: false,
            kkt: Some(kkt.clone()),
            ..self.base.clone()
        };
        let out = self.solve(&opts).ok()?;
        let iterations = spent(&out);
        let solved = out.solution.as_ref()?.status.is_success();
        let warm = out.warm.filter(|_| solved)?;
        Some((Seed::Warm(Arc::new(warm)), iterations))
    }

    /// The points of one segment, in order, each from the nearest solved
    /// point of the segment or the root; the rows and how many the store
    /// had before this run (`fresh`: a point this run saved before the
    /// segments, the root that did not solve).
    fn segment(
        &self,
        seg: Range<usize>,
        root: Option<&Root>,
        fresh: Option<usize>,
    ) -> Result<(Vec<Row>, usize), Error> {
        let mut rows = Vec::new();
        let mut seeds: Vec<(usize, Seed)> = Vec::new();
        if let Some(r) = root {
            seeds.push((r.point, Seed::Warm(r.warm.clone())));
        }
        let mut reused = 0;
        // One KKT analysis for the segment's points (the same pattern).
        let kkt = KktCache::default();
        for p in seg {
            if let Some(r) = root.filter(|r| r.point == p) {
                // Solved before the segments (and saved there if new).
                rows.push(r.row.clone());
                reused += usize::from(r.stored);
                continue;
            }
            if let Some(row) = self.store.done(p) {
                let seed = self.study.warm_start && seeds.iter().all(|s| s.0 != p);
                if row.status.is_success() && seed {
                    if let Some(sol) = self.store.solution(p) {
                        seeds.push((p, Seed::Solution(Box::new(sol))));
                    }
                }
                rows.push(row);
                reused += usize::from(fresh != Some(p));
                continue;
            }
            if self.stopped() {
                break;
            }
            let (row, solution, warm) = self.point(p, &seeds, &kkt);
            if row.status == SolveStatus::Interrupted {
                // Not a result: solved again when the study resumes.
                break;
            }
            self.store
                .save(&row, solution.as_ref())
                .map_err(|rendered| Error::Study { rendered })?;
            (self.progress)(&row);
            if let (true, Some(w), true) = (row.status.is_success(), warm, self.study.warm_start) {
                seeds.push((p, Seed::Warm(Arc::new(w))));
            }
            rows.push(row);
        }
        Ok((rows, reused))
    }

    /// Solves point `p` from the nearest of `seeds` (the latest of equally
    /// near ones), through the chain when there is none or that fails.
    fn point(
        &self,
        p: usize,
        seeds: &[(usize, Seed)],
        kkt: &KktCache,
    ) -> (Row, Option<OcpSolution>, Option<Warm>) {
        let study = self.study;
        let nearest = seeds.iter().rev().min_by(|a, b| {
            let d =
                |q: usize| design::distance2(&study.points[q], &study.points[p], &study.parameters);
            d(a.0).total_cmp(&d(b.0))
        });
        self.point_from(
            p,
            nearest.map(|(q, s)| (Some(*q), s)),
            0,
            Instant::now(),
            kkt,
        )
    }

    /// Solves point `p` from `seed` (of the solved point `from`, or of the
    /// problem with its own values when `from` is `None`), through the
    /// chain when there is none or that fails. The point's iterations and
    /// time count from `spent_before` iterations and from `t0`: those of
    /// making the seed, when it was made for this point alone.
    fn point_from(
        &self,
        p: usize,
        seed: Option<(Option<usize>, &Seed)>,
        spent_before: usize,
        t0: Instant,
        kkt: &KktCache,
    ) -> (Row, Option<OcpSolution>, Option<Warm>) {
        let study = self.study;
        let values: Vec<(String, f64)> = study
            .parameters
            .iter()
            .zip(&study.points[p])
            .map(|(s, &v)| (s.key.clone(), v))
            .collect();
        let mut iterations = spent_before;
        let mut start = PointStart::Chain;
        let mut from = None;
        if let Some((q, seed)) = seed {
            let (warm, guess, kind) = match seed {
                Seed::Warm(w) if q.is_none() => (Some(w.clone()), None, PointStart::Nominal),
                Seed::Warm(w) => (Some(w.clone()), None, PointStart::Neighbour),
                Seed::Solution(s) => (None, Some((**s).clone()), PointStart::NeighbourSolution),
            };
            let opts = Options {
                values: values.clone(),
                warm,
                guess,
                kkt: Some(kkt.clone()),
                ..self.base.clone()
            };
            let r = self.solve(&opts);
            from = q;
            if let Ok(out) = &r {
                iterations += spent(out);
                if let Some(sol) = &out.solution {
                    if sol.status.is_success() || sol.status == SolveStatus::Interrupted {
                        return self.row(p, values, t0, iterations, kind, from, r);
                    }
                }
            }
            start = if kind == PointStart::Nominal {
                PointStart::ChainAfterNominal
            } else {
                PointStart::ChainAfterNeighbour
            };
        }
        if self.stopped() {
            let r = Ok(chain::Outcome {
                solution: None,
                steps: Vec::new(),
                planned: 0,
                stopped: Some(0),
                solve_seconds: 0.0,
                sensitivity_seconds: 0.0,
                warm: None,
            });
            return self.row(p, values, t0, iterations, start, from, r);
        }
        let opts = Options {
            values: values.clone(),
            kkt: Some(kkt.clone()),
            ..self.base.clone()
        };
        let r = self.solve(&opts);
        if let Ok(out) = &r {
            iterations += spent(out);
        }
        self.row(p, values, t0, iterations, start, from, r)
    }

    fn solve(&self, opts: &Options) -> Result<chain::Outcome, Error> {
        let base = self
            .study
            .file
            .parent()
            .unwrap_or(std::path::Path::new("."));
        chain::run(
            self.program,
            self.top,
            base,
            self.registry,
            opts,
            &mut Silent::default(),
        )
    }

    /// The row of point `p` from a chain's outcome (or why it could not run).
    #[allow(clippy::too_many_arguments)]
    fn row(
        &self,
        p: usize,
        values: Vec<(String, f64)>,
        t0: Instant,
        iterations: usize,
        start: PointStart,
        from: Option<usize>,
        r: Result<chain::Outcome, Error>,
    ) -> (Row, Option<OcpSolution>, Option<Warm>) {
        let mut row = Row {
            point: p,
            values: values.iter().map(|(_, v)| *v).collect(),
            status: SolveStatus::NotSolved,
            final_time: f64::NAN,
            objective: f64::NAN,
            iterations,
            seconds: 0.0,
            start,
            from,
            sensitivities: Vec::new(),
            final_time_sensitivities: Vec::new(),
            message: None,
        };
        let mut out = (None, None);
        match r {
            Err(e) => row.message = Some(e.to_string()),
            Ok(o) => match o.solution {
                None => row.status = SolveStatus::Interrupted,
                Some(mut sol) => {
                    row.status = sol.status;
                    row.final_time = sol.final_time;
                    row.objective = sol.objective;
                    if self.study.sensitivities && !sol.status.is_success() {
                        // Derivatives at a point that is not an optimum
                        // (infeasible, not converged) are not dJ*/dp: the
                        // row gets NaN (empty cells, nulls), the solution
                        // none, and the message says why.
                        let nan = vec![f64::NAN; self.keys.len()];
                        row.sensitivities = nan.clone();
                        row.final_time_sensitivities = nan;
                        sol.sensitivities.clear();
                        row.message = Some(format!(
                            "no sensitivities: the solve ended {} (not at an optimum)",
                            sol.status
                        ));
                    } else if !sol.sensitivities.is_empty() {
                        let column = |pick: &dyn Fn(&vdm_runtime::solution::Sensitivity) -> f64| {
                            self.keys
                                .iter()
                                .map(|k| {
                                    sol.sensitivities
                                        .iter()
                                        .find(|s| &s.key == k)
                                        .map_or(f64::NAN, pick)
                                })
                                .collect::<Vec<f64>>()
                        };
                        row.sensitivities = column(&|s| s.d_objective);
                        if sol.sensitivities.iter().any(|s| s.d_final_time.is_some()) {
                            row.final_time_sensitivities =
                                column(&|s| s.d_final_time.unwrap_or(f64::NAN));
                        }
                    }
                    out = (Some(sol), o.warm);
                }
            },
        }
        row.seconds = t0.elapsed().as_secs_f64();
        (row, out.0, out.1)
    }
}

/// Refuses a study whose chain has a step that would need more than
/// `limit` bytes (`Options::max_memory`; `None`: no limit), before any
/// point is solved, naming the study's `intervals` (or its `problem`, on
/// the problem's own grid) with its line and column. The estimate is made
/// at the problem's own parameter values and the study's parameter file;
/// a step whose size cannot be estimated there is left to the points.
pub fn check_memory(
    study: &Study,
    program: &Program,
    registry: &dyn Registry,
    limit: Option<u64>,
) -> Result<(), Error> {
    let Some(limit) = limit else {
        return Ok(());
    };
    let top = crate::load::find_problem(program, &study.problem, &study.file)?;
    let steps = chain::plan(program, top, None, study.intervals, study.scheme);
    let file = study.params.as_deref().zip(study.params_text.as_deref());
    let mut models: Vec<(usize, Box<dyn vdm_runtime::model::Model>)> = Vec::new();
    let mut worst: Option<(u64, usize, usize)> = None;
    for (k, step) in steps.iter().enumerate() {
        let pr = &program.problems[step.problem];
        let Ok(values) = crate::problem::file_values_of_text(program, pr, file)
            .and_then(|v| crate::problem::set_values(program, pr, v))
        else {
            continue;
        };
        let Ok(spec) =
            crate::problem::ocp_spec(program, pr, &values, Some(step.intervals), step.scheme)
        else {
            continue;
        };
        if !models.iter().any(|(p, _)| *p == step.problem) {
            let Ok((m, _)) = crate::load::model_for(program, step.problem, registry, false) else {
                continue;
            };
            models.push((step.problem, m));
        }
        let model = &models
            .iter()
            .find(|(p, _)| *p == step.problem)
            .expect("made")
            .1;
        let Ok(estimate) = vdm_runtime::collocation::memory_estimate(model.as_ref(), &spec) else {
            continue;
        };
        if estimate > limit && worst.is_none_or(|w| estimate > w.0) {
            worst = Some((estimate, k, spec.intervals));
        }
    }
    let Some((estimate, k, intervals)) = worst else {
        return Ok(());
    };
    let name = &program.problems[steps[k].problem].name;
    let which = if k + 1 == steps.len() {
        "the final step".to_string()
    } else {
        format!("step {} of {} of its chain", k + 1, steps.len())
    };
    let (at, asked) = match (&study.intervals_at, study.intervals) {
        (Some(at), Some(n)) => (at.as_str(), format!("`intervals` = {n}")),
        _ => (
            study.problem_at.as_str(),
            format!("problem `{}` on its own grid", study.problem),
        ),
    };
    Err(Error::Study {
        rendered: format!(
            "{at}: {asked}: {which}, problem `{name}` on {intervals} intervals, needs about {} MB, \
             more than the {} MB a point may use (the memory available, shared by the threads): \
             choose fewer intervals, or fewer threads",
            estimate >> 20,
            limit >> 20
        ),
    })
}

/// Iterations of every step of a chain, failed first attempts included.
fn spent(out: &chain::Outcome) -> usize {
    out.steps
        .iter()
        .map(|s| s.iterations + s.failed_attempt.map_or(0, |f| f.2))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_of_a_point_that_did_not_solve_reads_back_with_its_nans() {
        let row = Row {
            point: 3,
            values: vec![1.0],
            status: SolveStatus::NotSolved,
            final_time: f64::NAN,
            objective: f64::NAN,
            iterations: 0,
            seconds: 0.1,
            start: PointStart::Chain,
            from: None,
            sensitivities: vec![0.5, f64::NAN],
            final_time_sensitivities: Vec::new(),
            message: Some("why".into()),
        };
        let text = serde_json::to_string(&row).unwrap();
        assert!(text.contains("\"final_time\":null"), "{text}");
        let back: Row = serde_json::from_str(&text).unwrap();
        assert!(back.final_time.is_nan() && back.objective.is_nan());
        assert_eq!(back.sensitivities[0], 0.5);
        assert!(back.sensitivities[1].is_nan());
        assert_eq!(back.message, row.message);
    }
}
