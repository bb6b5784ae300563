//! A setup study as a TOML file, read and checked against the problem's
//! model before anything is solved: which `.vdm` problem, which parameters
//! and their values (a grid of every combination, a list of points, or a
//! Latin hypercube), and how to solve the points. Every error names the
//! study file, line and column; the checker reports all of them at once.
//!
//! ```toml
//! file = "../models/corner90.vdm"   # relative to the study file
//! problem = "corner90_lsd"
//! params = "../models/fsae.toml"    # optional parameter file
//! intervals = 200                    # optional: the final grid
//! sensitivities = true               # dJ*/dp of every parameter per point
//! segment = 8                        # points per warm-start chain
//! warm_start = true                  # false: every point through the chain
//! design = "grid"                    # grid (default), list, latin_hypercube
//!
//! [[parameter]]
//! key = "chassis.m"
//! values = ["260 kg", "280 kg", "300 kg"]
//!
//! [[parameter]]
//! key = "engine.gear"
//! range = [4.0, 5.0]
//! steps = 5
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;
use vdm_dsl::checked::{Param, Program};
use vdm_dsl::source::SourceMap;
use vdm_runtime::collocation::Scheme;

use super::design::{self, Design};
use crate::load::Loaded;
use crate::Error;

/// Points of one warm-start chain, when the study does not say.
pub const DEFAULT_SEGMENT: usize = 8;

/// The most points a study may have: a larger one is a typing error more
/// often than a plan (split it into studies, or shard it).
pub const MAX_POINTS: usize = 1_000_000;

/// The finest final grid a study may ask for (`intervals`): the limit of
/// `vdm solve --nodes`.
pub const MAX_INTERVALS: usize = 1_000_000;

/// A parameter of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct Swept {
    /// Its key (`chassis.m`).
    pub key: String,
    /// Its unit as the model declares it.
    pub unit: String,
    /// Its values (SI): the grid's or the list's, or the two ends of a Latin
    /// hypercube's range.
    pub values: Vec<f64>,
}

/// A checked study.
#[derive(Clone, Debug)]
pub struct Study {
    /// The study file.
    pub path: PathBuf,
    /// The `.vdm` file of the problem.
    pub file: PathBuf,
    /// The problem.
    pub problem: String,
    /// The parameter file applied to every point, if any.
    pub params: Option<PathBuf>,
    /// Its text, read once when the study is loaded: the fingerprint and
    /// every point use these values, whatever happens to the file later.
    pub params_text: Option<std::sync::Arc<str>>,
    /// The final grid (the problem's where `None`).
    pub intervals: Option<usize>,
    /// Where the study sets `intervals` (`FILE:LINE:COL`), for messages.
    pub intervals_at: Option<String>,
    /// Where the study names its `problem` (`FILE:LINE:COL`), for messages.
    pub problem_at: String,
    /// The final step's scheme (the problem's where `None`).
    pub scheme: Option<Scheme>,
    /// Whether every point's sensitivities are computed.
    pub sensitivities: bool,
    /// Points per warm-start chain ([`super::segments`]).
    pub segment: usize,
    /// Whether points start from solved neighbours (`warm_start = false`:
    /// every point through the problem's chain, independent of the others).
    pub warm_start: bool,
    /// How the points are formed.
    pub design: Design,
    /// The parameters, in the file's order.
    pub parameters: Vec<Swept>,
    /// The points (one value per parameter, SI), in neighbour order: each
    /// near the one before it.
    pub points: Vec<Vec<f64>>,
    /// A hash of everything the results depend on: the study's points and
    /// settings, the text of the `.vdm` files and of the parameter file.
    pub fingerprint: u64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    file: Spanned<String>,
    problem: Spanned<String>,
    params: Option<Spanned<String>>,
    intervals: Option<Spanned<i64>>,
    scheme: Option<Spanned<String>>,
    #[serde(default)]
    sensitivities: bool,
    segment: Option<Spanned<i64>>,
    warm_start: Option<bool>,
    design: Option<Spanned<String>>,
    points: Option<Spanned<i64>>,
    seed: Option<Spanned<i64>>,
    #[serde(default)]
    parameter: Vec<Spanned<ParameterFile>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterFile {
    key: Spanned<String>,
    values: Option<Spanned<Vec<Spanned<toml::Value>>>>,
    range: Option<Spanned<Vec<Spanned<toml::Value>>>>,
    steps: Option<Spanned<i64>>,
}

/// The errors of one study file, each at its line and column.
struct Errors<'a> {
    map: SourceMap,
    name: &'a str,
    list: Vec<String>,
}

impl Errors<'_> {
    /// `FILE:LINE:COL` of a byte offset of the study.
    fn location(&self, offset: usize) -> String {
        let (line, col) = self.map.files()[0].line_col(offset);
        format!("{}:{line}:{col}", self.name)
    }
    fn at(&mut self, span: std::ops::Range<usize>, message: impl Into<String>) {
        let at = self.location(span.start);
        self.list.push(format!("{at}: {}", message.into()));
    }
    fn of<T>(&mut self, s: &Spanned<T>, message: impl Into<String>) {
        self.at(s.span(), message);
    }
}

/// Reads and checks the study at `path`: its `.vdm` files checked, its
/// parameter file's keys and values checked against the models of the
/// problem's chain, its parameters known to the problem's model, free (not
/// `set` nor `optimize`d by the problem) and inside their declared ranges,
/// its grid at most [`MAX_INTERVALS`], its design non-empty and without a
/// point twice. Returns the study and the checked program.
pub fn read(path: &Path) -> Result<(Study, Loaded), Error> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::Study {
        rendered: format!("{name}: cannot read: {e}"),
    })?;
    parse(path, &text)
}

/// [`read`] of a study's text (`path` names it and anchors its relative paths).
pub fn parse(path: &Path, text: &str) -> Result<(Study, Loaded), Error> {
    let name = path.display().to_string();
    let mut map = SourceMap::new();
    map.add(name.clone(), Some(path.to_path_buf()), text);
    let mut errs = Errors {
        map,
        name: &name,
        list: Vec::new(),
    };
    let raw: StudyFile = match toml::from_str(text) {
        Ok(r) => r,
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            errs.at(span, format!("not a valid study: {}", e.message()));
            return Err(study_error(errs));
        }
    };
    let base = path.parent().unwrap_or(Path::new("."));
    let file = base.join(raw.file.get_ref());
    if file.is_dir() {
        errs.of(
            &raw.file,
            format!(
                "{} is a folder: `file` names the problem's .vdm file",
                file.display()
            ),
        );
        return Err(study_error(errs));
    }
    if !file.is_file() {
        errs.of(&raw.file, format!("no such file: {}", file.display()));
        return Err(study_error(errs));
    }
    let loaded = crate::load::check(std::slice::from_ref(&file))?;
    let program = &loaded.program;
    let Some(top) = program
        .problems
        .iter()
        .position(|p| &p.name == raw.problem.get_ref())
    else {
        let known: Vec<&str> = program.problems.iter().map(|p| p.name.as_str()).collect();
        errs.of(
            &raw.problem,
            format!(
                "no problem `{}` in {} (problems: {})",
                raw.problem.get_ref(),
                file.display(),
                known.join(", ")
            ),
        );
        return Err(study_error(errs));
    };
    let params = raw.params.as_ref().map(|p| base.join(p.get_ref()));
    let mut params_text: Option<std::sync::Arc<str>> = None;
    if let (Some(p), Some(f)) = (&raw.params, &params) {
        if f.is_dir() {
            errs.of(
                p,
                format!(
                    "{} is a folder: `params` names a TOML parameter file",
                    f.display()
                ),
            );
        } else {
            match std::fs::read_to_string(f) {
                Ok(text) => {
                    if let Err(m) = super::param_file::check(program, top, f, &text) {
                        errs.of(p, format!("in the parameter file {m}"));
                    }
                    params_text = Some(text.into());
                }
                Err(e) => errs.of(p, format!("cannot read {}: {e}", f.display())),
            }
        }
    }
    let intervals = raw.intervals.as_ref().and_then(|n| {
        let v = *n.get_ref();
        if v < 1 {
            errs.of(n, format!("`intervals` must be at least 1, found {v}"));
        } else if v as u64 > MAX_INTERVALS as u64 {
            errs.of(
                n,
                format!(
                    "`intervals` must be at most {MAX_INTERVALS} (the limit of `vdm solve --nodes`), found {v}"
                ),
            );
        }
        usize::try_from(v)
            .ok()
            .filter(|&v| (1..=MAX_INTERVALS).contains(&v))
    });
    let intervals_at = raw
        .intervals
        .as_ref()
        .map(|n| errs.location(n.span().start));
    let problem_at = errs.location(raw.problem.span().start);
    let scheme = raw.scheme.as_ref().and_then(|s| {
        let found = crate::problem::scheme(s.get_ref());
        if found.is_none() {
            let names: Vec<&str> = Scheme::ALL.iter().map(|s| s.name()).collect();
            errs.of(
                s,
                format!(
                    "unknown scheme `{}` (expected one of {})",
                    s.get_ref(),
                    names.join(", ")
                ),
            );
        }
        found
    });
    let segment = match &raw.segment {
        None => DEFAULT_SEGMENT,
        Some(s) if *s.get_ref() >= 1 => *s.get_ref() as usize,
        Some(s) => {
            errs.of(
                s,
                format!("`segment` must be at least 1, found {}", s.get_ref()),
            );
            DEFAULT_SEGMENT
        }
    };
    let design = design_of(&raw, &mut errs);
    let parameters = parameters(program, top, &raw, design, &mut errs);
    if !errs.list.is_empty() {
        return Err(study_error(errs));
    }
    match design::count(design, &parameters) {
        Some(0) => errs.at(0..0, "the study has no point"),
        Some(n) if n <= MAX_POINTS => {}
        n => errs.at(
            0..0,
            format!(
                "the study has {} points, more than the {MAX_POINTS} a study may have",
                n.map_or("too many".to_string(), |n| n.to_string())
            ),
        ),
    }
    if !errs.list.is_empty() {
        return Err(study_error(errs));
    }
    let points = design::points(design, &parameters);
    if design == Design::List {
        // A grid's values and a hypercube's strata are distinct; a list's
        // points may repeat.
        let mut order: Vec<usize> = (0..points.len()).collect();
        let bits = |p: &Vec<f64>| p.iter().map(|v| (v + 0.0).to_bits()).collect::<Vec<u64>>();
        order.sort_by_key(|&i| (bits(&points[i]), i));
        for w in order.windows(2) {
            if bits(&points[w[0]]) == bits(&points[w[1]]) {
                let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
                let values: Vec<String> = parameters
                    .iter()
                    .zip(&points[a])
                    .map(|(p, v)| format!("{} = {v}", p.key))
                    .collect();
                let span = raw.design.as_ref().map_or(0..0, |d| d.span());
                errs.at(
                    span,
                    format!(
                        "design = \"list\": points {a} and {b} are the same ({}): the point would be solved twice",
                        values.join(", ")
                    ),
                );
                return Err(study_error(errs));
            }
        }
    }
    let mut study = Study {
        path: path.to_path_buf(),
        file,
        problem: raw.problem.into_inner(),
        params,
        params_text,
        intervals,
        intervals_at,
        problem_at,
        scheme,
        sensitivities: raw.sensitivities,
        segment,
        warm_start: raw.warm_start.unwrap_or(true),
        design,
        parameters,
        points,
        fingerprint: 0,
    };
    study.fingerprint = fingerprint(&study, program)?;
    Ok((study, loaded))
}

fn study_error(errs: Errors<'_>) -> Error {
    Error::Study {
        rendered: errs.list.join("\n"),
    }
}

fn design_of(raw: &StudyFile, errs: &mut Errors<'_>) -> Design {
    let name = raw.design.as_ref().map_or("grid", |d| d.get_ref().as_str());
    let lhs = name == "latin_hypercube";
    if !lhs {
        for (field, v) in [("points", &raw.points), ("seed", &raw.seed)] {
            if let Some(v) = v {
                errs.of(
                    v,
                    format!("`{field}` belongs to design = \"latin_hypercube\" only"),
                );
            }
        }
    }
    match name {
        "grid" => Design::Grid,
        "list" => Design::List,
        "latin_hypercube" => {
            let points = match &raw.points {
                Some(p) if *p.get_ref() >= 1 => *p.get_ref() as usize,
                Some(p) => {
                    errs.of(
                        p,
                        format!("`points` must be at least 1, found {}", p.get_ref()),
                    );
                    1
                }
                None => {
                    let d = raw.design.as_ref().expect("the design was named");
                    errs.of(d, "a Latin hypercube needs `points = K`");
                    1
                }
            };
            let seed = match &raw.seed {
                Some(s) if *s.get_ref() >= 0 => *s.get_ref() as u64,
                Some(s) => {
                    errs.of(
                        s,
                        format!("`seed` must be at least 0, found {}", s.get_ref()),
                    );
                    0
                }
                None => 0,
            };
            Design::LatinHypercube { points, seed }
        }
        other => {
            let d = raw.design.as_ref().expect("the design was named");
            errs.of(
                d,
                format!("unknown design `{other}` (expected grid, list or latin_hypercube)"),
            );
            Design::Grid
        }
    }
}

/// The study's parameters, checked against problem `top`'s model.
fn parameters(
    program: &Program,
    top: usize,
    raw: &StudyFile,
    design: Design,
    errs: &mut Errors<'_>,
) -> Vec<Swept> {
    let pr = &program.problems[top];
    let m = &program.models[pr.model];
    if raw.parameter.is_empty() {
        errs.at(
            0..0,
            "the study names no parameter: add a [[parameter]] table with a key and its values",
        );
    }
    let mut out: Vec<Swept> = Vec::new();
    let mut lengths: Vec<(usize, std::ops::Range<usize>)> = Vec::new();
    for entry in &raw.parameter {
        let e = entry.get_ref();
        let key = e.key.get_ref();
        let Some(i) = m.params.iter().position(|p| &p.key == key) else {
            let near = m
                .params
                .iter()
                .map(|p| &p.key)
                .min_by_key(|k| crate::params::distance(k, key))
                .filter(|k| crate::params::distance(k, key) <= 3);
            let hint = near.map_or(String::new(), |k| format!(" (did you mean `{k}`?)"));
            errs.of(
                &e.key,
                format!("`{key}` is not a parameter of model `{}`{hint}", m.name),
            );
            continue;
        };
        let p = &m.params[i];
        if out.iter().any(|s| &s.key == key) {
            errs.of(&e.key, format!("`{key}` is named twice"));
            continue;
        }
        if pr.set.iter().any(|(j, _)| *j == i) {
            errs.of(
                &e.key,
                format!(
                    "problem `{}` sets `{}` (`set`): a swept value would be overridden",
                    pr.name, p.name
                ),
            );
            continue;
        }
        if pr.optimize.iter().any(|b| b.name == p.name) {
            errs.of(
                &e.key,
                format!(
                    "problem `{}` optimizes `{}`: its value is the solver's, not the study's",
                    pr.name, p.name
                ),
            );
            continue;
        }
        let Some(values) = values_of(p, e, entry, design, errs) else {
            continue;
        };
        lengths.push((values.len(), entry.span()));
        out.push(Swept {
            key: key.clone(),
            unit: p.unit.to_string(),
            values,
        });
    }
    if design == Design::List {
        if let Some((n, _)) = lengths.first().cloned() {
            for (len, span) in &lengths[1..] {
                if *len != n {
                    errs.at(
                        span.clone(),
                        format!(
                            "design = \"list\" pairs the i-th values of every parameter: this one has {len} values, the first {n}"
                        ),
                    );
                }
            }
        }
    }
    out
}

/// One parameter's values: `values = [...]`, or `range = [lo, hi]` with
/// `steps` (a grid's or a list's) or without (a Latin hypercube's range).
fn values_of(
    p: &Param,
    e: &ParameterFile,
    entry: &Spanned<ParameterFile>,
    design: Design,
    errs: &mut Errors<'_>,
) -> Option<Vec<f64>> {
    let lhs = matches!(design, Design::LatinHypercube { .. });
    let convert = |v: &toml::Value, errs: &mut Errors<'_>, span: std::ops::Range<usize>| {
        crate::params::quantity(p, v)
            .map_err(|m| errs.at(span, format!("`{}`: {m}", e.key.get_ref())))
            .ok()
    };
    match (&e.values, &e.range) {
        (Some(v), None) => {
            if lhs {
                errs.of(
                    v,
                    "a Latin hypercube samples a `range = [lo, hi]`, not `values`",
                );
                return None;
            }
            if let Some(s) = &e.steps {
                errs.of(s, "`steps` divides a `range`; `values` lists every value");
            }
            if v.get_ref().is_empty() {
                errs.of(v, format!("`{}` has no value", e.key.get_ref()));
                return None;
            }
            let out: Vec<Option<f64>> = v
                .get_ref()
                .iter()
                .map(|x| convert(x.get_ref(), errs, x.span()))
                .collect();
            let out: Vec<f64> = out.into_iter().collect::<Option<_>>()?;
            if design == Design::Grid {
                // A value twice repeats every point that has it.
                for (j, x) in out.iter().enumerate() {
                    if let Some(i) = out[..j].iter().position(|y| y == x) {
                        errs.at(
                            v.get_ref()[j].span(),
                            format!(
                                "`{}`: the value {x} is given twice (values {} and {}): the grid would solve every point with it twice",
                                e.key.get_ref(),
                                i + 1,
                                j + 1
                            ),
                        );
                        return None;
                    }
                }
            }
            Some(out)
        }
        (None, Some(r)) => {
            let ends = r.get_ref();
            if ends.len() != 2 {
                errs.of(
                    r,
                    format!("`range` is [lo, hi], found {} values", ends.len()),
                );
                return None;
            }
            let lo = convert(ends[0].get_ref(), errs, ends[0].span());
            let hi = convert(ends[1].get_ref(), errs, ends[1].span());
            let (lo, hi) = (lo?, hi?);
            if lo > hi {
                errs.of(r, format!("`range` [{lo}, {hi}] is empty: lo > hi"));
                return None;
            }
            if lhs && lo == hi {
                errs.of(
                    r,
                    format!(
                        "`range` [{lo}, {hi}] is a single value: a Latin hypercube samples a range with lo < hi (a value that stays fixed belongs in the `params` file)"
                    ),
                );
                return None;
            }
            if let (false, true, Some(s)) = (lhs, lo == hi, &e.steps) {
                let n = *s.get_ref();
                if n > 1 {
                    errs.of(
                        r,
                        format!(
                            "`range` [{lo}, {hi}] is a single value, which `steps = {n}` would repeat {n} times: give `values = [{lo}]`, the value in the `params` file, or a range with lo < hi"
                        ),
                    );
                    return None;
                }
            }
            if lhs {
                if let Some(s) = &e.steps {
                    errs.of(s, "a Latin hypercube places its own points: no `steps`");
                    return None;
                }
                return Some(vec![lo, hi]);
            }
            let Some(s) = &e.steps else {
                errs.of(r, "a `range` in a grid or list needs `steps = n` (values from lo to hi, ends included)");
                return None;
            };
            let n = *s.get_ref();
            if n < 1 || (n == 1 && lo != hi) {
                errs.of(
                    s,
                    format!("`steps` must be at least 2 for a range with lo < hi, found {n}"),
                );
                return None;
            }
            if n as usize > MAX_POINTS {
                errs.of(s, format!("`steps` = {n} is more than {MAX_POINTS}"));
                return None;
            }
            let n = n as usize;
            Some(
                (0..n)
                    .map(|k| {
                        if n == 1 {
                            lo
                        } else if k + 1 == n {
                            hi
                        } else {
                            lo + (hi - lo) * k as f64 / (n - 1) as f64
                        }
                    })
                    .collect(),
            )
        }
        (Some(v), Some(_)) => {
            errs.of(v, "give `values` or `range`, not both");
            None
        }
        (None, None) => {
            errs.of(
                entry,
                format!(
                    "`{}` needs `values = [...]` or `range = [lo, hi]`",
                    e.key.get_ref()
                ),
            );
            None
        }
    }
}

/// FNV-1a, 64 bits: stable across platforms and Rust versions, unlike
/// std's hasher, so that shards on other machines agree.
struct Fnv(u64);

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
        // A separator, so that ("ab", "c") and ("a", "bc") differ.
        self.0 ^= 0xff;
        self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
    }
}

fn fingerprint(study: &Study, program: &Program) -> Result<u64, Error> {
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    h.bytes(study.problem.as_bytes());
    for f in program.sources.files() {
        h.bytes(f.text.as_bytes());
    }
    if let Some(text) = &study.params_text {
        h.bytes(text.as_bytes());
    }
    h.bytes(format!("{:?} {:?}", study.intervals, study.scheme.map(|s| s.name())).as_bytes());
    h.bytes(&[u8::from(study.sensitivities)]);
    h.bytes(&(study.segment as u64).to_le_bytes());
    h.bytes(&[u8::from(study.warm_start)]);
    for s in &study.parameters {
        h.bytes(s.key.as_bytes());
    }
    for p in &study.points {
        for v in p {
            h.bytes(&v.to_bits().to_le_bytes());
        }
    }
    Ok(h.0)
}
