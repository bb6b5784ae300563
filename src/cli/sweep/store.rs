//! The folder of a study run: `study.json` (the manifest: which study,
//! which shard, its points), `points/pNNNNNN.json` (each point's solution)
//! and `points/pNNNNNN.row.json` (its row, written after the solution, so
//! that a row always has its solution), then the table and the figures.
//! Every file is written atomically (a temporary file renamed over it).
//! A point whose row is there is done: a run of the same study into the
//! same folder resumes. A folder of another study, or of another shard, is
//! refused before anything is solved.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use vdm::sweep::{self, Row, Shard, Store, Study};
use vdm_runtime::solution::{write_atomic, OcpSolution};

/// A parameter of the study, as the manifest keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Column {
    /// Its key.
    pub key: String,
    /// Its SI unit.
    pub unit: String,
    /// Its values (a grid's, a list's, or a hypercube's range).
    pub values: Vec<f64>,
}

/// `study.json`: what a folder holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The study file, as given.
    pub study: String,
    /// The study's fingerprint (hex): shards of one study share it.
    pub fingerprint: String,
    /// The problem.
    pub problem: String,
    /// The design: `grid`, `list` or `latin_hypercube`.
    pub design: String,
    /// The parameters.
    pub parameters: Vec<Column>,
    /// The keys of the sensitivities' columns (empty without them).
    pub sensitivity_keys: Vec<String>,
    /// Points of the whole study.
    pub points: usize,
    /// This folder's slice, `i/n`, if it is one.
    pub shard: Option<String>,
    /// The points of this folder, in order.
    pub shard_points: Vec<usize>,
}

impl Manifest {
    /// The manifest of `study`'s `shard` (the model's parameter keys
    /// `keys` head the sensitivities' columns).
    pub fn new(study: &Study, shard: Option<Shard>, keys: &[String]) -> Manifest {
        Manifest {
            study: study.path.display().to_string(),
            fingerprint: format!("{:016x}", study.fingerprint),
            problem: study.problem.clone(),
            design: match study.design {
                sweep::Design::Grid => "grid",
                sweep::Design::List => "list",
                sweep::Design::LatinHypercube { .. } => "latin_hypercube",
            }
            .to_string(),
            parameters: study
                .parameters
                .iter()
                .map(|s| Column {
                    key: s.key.clone(),
                    unit: s.unit.clone(),
                    values: s.values.clone(),
                })
                .collect(),
            sensitivity_keys: if study.sensitivities {
                keys.to_vec()
            } else {
                Vec::new()
            },
            points: study.points.len(),
            shard: shard.map(|s| s.to_string()),
            shard_points: sweep::shard_segments(study, shard)
                .into_iter()
                .flatten()
                .collect(),
        }
    }

    /// Reads `dir/study.json`.
    pub fn read(dir: &Path) -> Result<Manifest, String> {
        let path = dir.join("study.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a study manifest: {e}", path.display()))
    }
}

/// Whether `dir` holds nothing but shard folders (`shard-i-of-n`, the
/// default place of a study's shards, which merge into it).
fn only_shards(dir: &Path) -> bool {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return false;
    };
    entries.into_iter().all(|e| {
        e.is_ok_and(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            e.path().is_dir() && name.starts_with("shard-") && name.contains("-of-")
        })
    })
}

/// A folder as a [`Store`].
pub struct Folder {
    dir: PathBuf,
}

impl Folder {
    /// Opens `dir` for `manifest`: creates it, or checks that what it holds
    /// is the same study and shard (then its points are reused).
    pub fn open(dir: &Path, manifest: &Manifest) -> Result<Folder, String> {
        if dir.join("study.json").exists() {
            let old = Manifest::read(dir)?;
            if old.fingerprint != manifest.fingerprint {
                return Err(format!(
                    "{} holds the results of another study (or of this one before its files changed): \
                     choose another --out, or remove the folder",
                    dir.display()
                ));
            }
            if old.shard != manifest.shard {
                let name =
                    |s: &Option<String>| s.clone().unwrap_or_else(|| "the whole study".into());
                return Err(format!(
                    "{} holds shard {} of this study, not {}: choose another --out",
                    dir.display(),
                    name(&old.shard),
                    name(&manifest.shard)
                ));
            }
        } else if dir.exists() && !only_shards(dir) {
            return Err(format!(
                "{} exists and is not a study folder: choose another --out",
                dir.display()
            ));
        }
        std::fs::create_dir_all(dir.join("points"))
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        let text = serde_json::to_string_pretty(manifest).expect("a manifest serialises");
        write_atomic(&dir.join("study.json"), text.as_bytes())
            .map_err(|e| format!("cannot write in {}: {e}", dir.display()))?;
        Ok(Folder {
            dir: dir.to_path_buf(),
        })
    }

    fn path(&self, point: usize, ext: &str) -> PathBuf {
        self.dir.join("points").join(format!("p{point:06}.{ext}"))
    }

    /// The rows of `points` that are done.
    pub fn rows(&self, points: &[usize]) -> Vec<Row> {
        points.iter().filter_map(|&p| self.done(p)).collect()
    }
}

impl Store for Folder {
    fn done(&self, point: usize) -> Option<Row> {
        let text = std::fs::read_to_string(self.path(point, "row.json")).ok()?;
        serde_json::from_str::<Row>(&text)
            .ok()
            .filter(|r| r.point == point)
    }

    fn solution(&self, point: usize) -> Option<OcpSolution> {
        OcpSolution::read_json(&self.path(point, "json")).ok()
    }

    fn save(&self, row: &Row, solution: Option<&OcpSolution>) -> Result<(), String> {
        if let Some(sol) = solution {
            let path = self.path(row.point, "json");
            sol.write_json(&path)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        let path = self.path(row.point, "row.json");
        let text = serde_json::to_string(row).expect("a row serialises");
        write_atomic(&path, text.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
    }
}
