//! Checkpoint files of an optimise run, in `OUT/checkpoint/`, so that `--resume OUT` continues
//! an interrupted run to the same result, bit for bit.
//!
//! Layout (all JSON, each written atomically):
//! - `meta.json`: the caller's context (the resolved config, the vehicle description …), the
//!   selected parameters and the Sobol step's summary. Written before the baseline (without a
//!   selection) and again after the selection step.
//! - `records-NNNNNN.json`: the evaluation records in chunks, appended one chunk per
//!   checkpoint (so a long run writes each record once).
//! - `state.json`: the optimiser's complete state ([`OptimiserState`]: the efficient
//!   optimiser's or MSSA's) and how many chunks and records belong to it. Rewritten after the
//!   baseline, every [`monorail_study::driver::SOBOL_CHECKPOINT_ROWS`] Sobol rows, after each
//!   iteration (efficient) or temperature level (MSSA) and after the batch at which Ctrl-C
//!   arrived. A chunk written just before an interruption
//!   but not yet counted here is ignored on resume.
//!
//! A fresh run stages its checkpoint in `OUT/checkpoint.new/` and swaps it in only once it is
//! complete (meta, records, state), moving a finished earlier run's checkpoint and results to
//! `OUT/previous/`: a run that fails never destroys the last good checkpoint or result.
//!
//! Floats round-trip exactly: serde_json is built with `float_roundtrip`, and non-finite values
//! inside the optimiser state use its own string encoding.
//!
//! Integrity: `meta.json` holds a digest of its context (configuration, vehicle, parameter
//! list, track seeds) and `state.json` digests of every record counted and of the optimiser
//! state, each FNV-1a 64 (Fowler–Noll–Vo, IETF draft-eastlake-fnv) of the canonical JSON (keys
//! sorted). On load the digests are recomputed and every field is checked (lengths, ranges,
//! stage order, finite scores); an edited or corrupt checkpoint is refused with its file and
//! field. The digests detect edits and corruption, they are not a defence against forgery.

use std::path::{Path, PathBuf};

use anyhow::Context;
use monorail_study::driver::OptimiserState;
use serde::{Deserialize, Serialize, de::DeserializeOwned};

use crate::{
    output::{input_error, write_json},
    pipeline::evaluations::EvaluationRecord,
};

/// Version of the layout; other versions are refused.
const VERSION: u32 = 3;

/// FNV-1a, 64 bit (Fowler–Noll–Vo; IETF draft-eastlake-fnv): offset basis and prime.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Digest(u64);

impl Digest {
    const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// The empty digest.
    pub(crate) fn new() -> Self {
        Self(Self::OFFSET_BASIS)
    }

    /// Feeds `bytes`.
    pub(crate) fn update(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            self.0 ^= u64::from(byte);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    /// Feeds the canonical JSON of `value` (keys sorted, floats shortest round-trip), then a
    /// separator.
    pub(crate) fn update_json<T: Serialize + ?Sized>(&mut self, value: &T) -> anyhow::Result<()> {
        let canonical = serde_json::to_value(value).context("serialising for the digest")?;
        self.update(canonical.to_string().as_bytes());
        self.update(b"\n");
        Ok(())
    }

    /// Hex text.
    pub(crate) fn hex(self) -> String {
        format!("{:016x}", self.0)
    }
}

/// The digest of one value's canonical JSON.
pub(crate) fn digest_of<T: Serialize + ?Sized>(value: &T) -> anyhow::Result<String> {
    let mut digest = Digest::new();
    digest.update_json(value)?;
    Ok(digest.hex())
}

/// `meta.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Meta<C, S> {
    /// Layout version.
    pub(crate) version: u32,
    /// The caller's context.
    pub(crate) context: C,
    /// Indices (into the parameter list) of the parameters the annealing moves (None: the
    /// selection step has not finished).
    pub(crate) selection: Option<Vec<usize>>,
    /// The Sobol step's summary, if it ran.
    pub(crate) sensitivity: Option<S>,
    /// Digest of `context`.
    pub(crate) context_digest: String,
}

/// `state.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct State {
    /// Layout version.
    pub(crate) version: u32,
    /// The optimiser state (None: the optimiser has not reached its first checkpoint).
    pub(crate) optimiser: Option<OptimiserState>,
    /// Record chunks that belong to this state.
    pub(crate) n_chunks: usize,
    /// Records in those chunks.
    pub(crate) n_records: usize,
    /// Digest of those records, in order.
    pub(crate) records_digest: String,
    /// Digest of `optimiser`.
    pub(crate) optimiser_digest: String,
}

/// Writes the checkpoint files of one run.
#[derive(Debug)]
pub(crate) struct CheckpointWriter {
    dir: PathBuf,
    n_chunks: usize,
    n_records: usize,
    records_digest: Digest,
    /// The output directory whose `checkpoint/` this staged checkpoint replaces once complete.
    staged_for: Option<PathBuf>,
    /// Set by SIGINT / SIGTERM: stop after the next checkpoint.
    stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// Result files of an optimise run, moved to `previous/` with its checkpoint when a new run
/// takes the directory over (besides every `*.svg`).
const RUN_FILES: [&str; 9] = [
    "checkpoint",
    "result.json",
    "best_vehicle.toml",
    "history.csv",
    "evaluations.csv",
    "pareto.csv",
    "run.json",
    "report.html",
    "sensitivity",
];

impl CheckpointWriter {
    /// A writer for a new checkpoint in `dir`.
    pub(crate) fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_owned(),
            n_chunks: 0,
            n_records: 0,
            records_digest: Digest::new(),
            staged_for: None,
            stop: None,
        }
    }

    /// A writer for a fresh run's checkpoint in `out/checkpoint.new/`, swapped in as
    /// `out/checkpoint/` by its first complete write (see the module doc).
    pub(crate) fn staged(out: &Path) -> anyhow::Result<Self> {
        let dir = out.join("checkpoint.new");
        if dir.exists() {
            std::fs::remove_dir_all(&dir)
                .with_context(|| format!("removing the stale {}", dir.display()))?;
        }
        Ok(Self { staged_for: Some(out.to_owned()), ..Self::new(&dir) })
    }

    /// Stop (resumably) after the next checkpoint once `flag` is set.
    pub(crate) fn with_stop_flag(
        mut self,
        flag: std::sync::Arc<std::sync::atomic::AtomicBool>,
    ) -> Self {
        self.stop = Some(flag);
        self
    }

    /// Swaps a complete staged checkpoint in: a finished earlier run's files go to
    /// `out/previous/` (replacing an older one), a leftover checkpoint without a result is
    /// dropped, then `checkpoint.new/` becomes `checkpoint/`.
    fn swap_in(&mut self) -> anyhow::Result<()> {
        let Some(out) = self.staged_for.take() else { return Ok(()) };
        let target = out.join("checkpoint");
        if out.join("result.json").is_file() {
            let previous = out.join("previous");
            if previous.exists() {
                std::fs::remove_dir_all(&previous)
                    .with_context(|| format!("removing {}", previous.display()))?;
            }
            std::fs::create_dir_all(&previous)
                .with_context(|| format!("creating {}", previous.display()))?;
            let svgs = std::fs::read_dir(&out)
                .with_context(|| format!("listing {}", out.display()))?
                .filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|name| name.ends_with(".svg"));
            let names: Vec<String> =
                RUN_FILES.iter().map(|s| (*s).to_owned()).chain(svgs).collect();
            for name in names {
                let from = out.join(&name);
                if from.exists() {
                    std::fs::rename(&from, previous.join(&name)).with_context(|| {
                        format!("moving {} to {}", from.display(), previous.display())
                    })?;
                }
            }
            tracing::info!("the earlier run in {} is now in {}", out.display(), previous.display());
        } else if target.exists() {
            std::fs::remove_dir_all(&target)
                .with_context(|| format!("removing {}", target.display()))?;
        }
        std::fs::rename(&self.dir, &target)
            .with_context(|| format!("renaming {} to {}", self.dir.display(), target.display()))?;
        self.dir = target;
        Ok(())
    }

    /// A writer that continues the checkpoint in `dir` whose state is `state` (as read by
    /// [`read_state`], with the records' running digest).
    pub(crate) fn resume(dir: &Path, state: &State, records_digest: Digest) -> Self {
        Self {
            n_chunks: state.n_chunks,
            n_records: state.n_records,
            records_digest,
            ..Self::new(dir)
        }
    }

    /// Writes `meta.json`.
    pub(crate) fn write_meta<C: Serialize, S: Serialize>(
        &self,
        context: &C,
        selection: Option<&[usize]>,
        sensitivity: Option<&S>,
    ) -> anyhow::Result<()> {
        #[derive(Serialize)]
        struct MetaRef<'a, C, S> {
            version: u32,
            context: &'a C,
            selection: Option<&'a [usize]>,
            sensitivity: Option<&'a S>,
            context_digest: String,
        }
        let context_digest = digest_of(context)?;
        write_json(
            &self.dir.join("meta.json"),
            &MetaRef { version: VERSION, context, selection, sensitivity, context_digest },
        )
    }

    /// Appends the records not yet written (`records[n_records..]`) as a new chunk, then
    /// rewrites `state.json` with `optimiser`.
    pub(crate) fn write(
        &mut self,
        records: &[EvaluationRecord],
        optimiser: Option<&OptimiserState>,
    ) -> anyhow::Result<()> {
        let new = &records[self.n_records.min(records.len())..];
        if !new.is_empty() {
            write_json(&self.dir.join(chunk_name(self.n_chunks)), &new)?;
            for record in new {
                self.records_digest.update_json(record)?;
            }
            self.n_chunks += 1;
            self.n_records = records.len();
        }
        #[derive(Serialize)]
        struct StateRef<'a> {
            version: u32,
            optimiser: Option<&'a OptimiserState>,
            n_chunks: usize,
            n_records: usize,
            records_digest: String,
            optimiser_digest: String,
        }
        write_json(
            &self.dir.join("state.json"),
            &StateRef {
                version: VERSION,
                optimiser,
                n_chunks: self.n_chunks,
                n_records: self.n_records,
                records_digest: self.records_digest.hex(),
                optimiser_digest: digest_of(&optimiser)?,
            },
        )?;
        self.swap_in()
    }

    /// Whether SIGINT / SIGTERM asked the run to stop.
    pub(crate) fn stop_requested(&self) -> bool {
        self.stop.as_ref().is_some_and(|flag| flag.load(std::sync::atomic::Ordering::SeqCst))
    }
}

fn chunk_name(idx: usize) -> String {
    format!("records-{idx:06}.json")
}

fn read_json<T: DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text = crate::pipeline::input::read_text(path)
        .map_err(|err| input_error(format!("--resume: {err:#}")))?;
    serde_json::from_str(&text).map_err(|err| {
        input_error(format!("--resume: {}: corrupt checkpoint: {err}", path.display()))
    })
}

/// A corrupt-checkpoint input error about `field` of `file` in `dir`.
fn corrupt(dir: &Path, file: &str, field: &str, message: impl std::fmt::Display) -> anyhow::Error {
    input_error(format!(
        "--resume: {}: field `{field}`: {message}; the checkpoint was edited or is corrupt \
         (start afresh without --resume, or restore the directory)",
        dir.join(file).display()
    ))
}

/// Refuses other layout versions, naming the file.
fn check_version(dir: &Path, file: &str, version: u32) -> anyhow::Result<()> {
    if version != VERSION {
        return Err(input_error(format!(
            "--resume: {}: checkpoint layout version {version} (this build reads {VERSION}): \
             finish that run with the version that started it, or start afresh",
            dir.join(file).display()
        )));
    }
    Ok(())
}

/// Reads `meta.json` of the checkpoint in `dir` and checks its context digest and its
/// selection against `n_params(context)`.
pub(crate) fn read_meta<C, S>(
    dir: &Path,
    n_params: impl Fn(&C) -> usize,
) -> anyhow::Result<Meta<C, S>>
where
    C: Serialize + DeserializeOwned,
    S: DeserializeOwned,
{
    let meta: Meta<C, S> = read_json(&dir.join("meta.json"))?;
    check_version(dir, "meta.json", meta.version)?;
    if digest_of(&meta.context)? != meta.context_digest {
        return Err(corrupt(
            dir,
            "meta.json",
            "context",
            "the configuration, vehicle or parameter list does not match its digest",
        ));
    }
    let n = n_params(&meta.context);
    let mut seen = vec![false; n];
    let Some(selection) = &meta.selection else { return Ok(meta) };
    for (idx, &param) in selection.iter().enumerate() {
        if param >= n || std::mem::replace(&mut seen[param], true) {
            return Err(corrupt(
                dir,
                "meta.json",
                &format!("selection[{idx}]"),
                format!("{param} is not a distinct parameter index below {n}"),
            ));
        }
    }
    if selection.is_empty() {
        return Err(corrupt(dir, "meta.json", "selection", "no parameter is selected"));
    }
    Ok(meta)
}

/// Reads `state.json` and the records it counts, checking both digests and every record
/// against `bounds` (the x-range of each parameter). Returns the records' running digest too.
pub(crate) fn read_state(
    dir: &Path,
    bounds: &[(f64, f64)],
) -> anyhow::Result<(State, Vec<EvaluationRecord>, Digest)> {
    let state: State = read_json(&dir.join("state.json"))?;
    check_version(dir, "state.json", state.version)?;
    if digest_of(&state.optimiser)? != state.optimiser_digest {
        return Err(corrupt(
            dir,
            "state.json",
            "optimiser",
            "the optimiser state does not match its digest",
        ));
    }
    if state.n_chunks > state.n_records {
        return Err(corrupt(
            dir,
            "state.json",
            "n_chunks",
            format!("{} chunks cannot hold {} records", state.n_chunks, state.n_records),
        ));
    }
    let mut records = Vec::new();
    let mut digest = Digest::new();
    for idx in 0..state.n_chunks {
        let name = chunk_name(idx);
        let chunk: Vec<EvaluationRecord> = read_json(&dir.join(&name))?;
        for (pos, record) in chunk.iter().enumerate() {
            let field = |f: &str| format!("[{pos}].{f}");
            let n = records.len() + pos;
            check_record(record, n, records.last().or(chunk[..pos].last()), bounds)
                .map_err(|(f, message)| corrupt(dir, &name, &field(f), message))?;
            digest.update_json(record)?;
        }
        records.extend(chunk);
        if records.len() > state.n_records {
            break;
        }
    }
    if records.len() != state.n_records {
        return Err(corrupt(
            dir,
            "state.json",
            "n_records",
            format!(
                "{} records in {} chunks, state.json says {}",
                records.len(),
                state.n_chunks,
                state.n_records
            ),
        ));
    }
    if digest.hex() != state.records_digest {
        return Err(corrupt(
            dir,
            "state.json",
            "records_digest",
            "the records do not match their digest (a record file was edited or replaced)",
        ));
    }
    Ok((state, records, digest))
}

/// Checks record number `n` (after `previous`): x within `bounds`, finite scores or an error,
/// the stages in order (one baseline first, then the Sobol step, then the annealing).
fn check_record(
    record: &EvaluationRecord,
    n: usize,
    previous: Option<&EvaluationRecord>,
    bounds: &[(f64, f64)],
) -> Result<(), (&'static str, String)> {
    use crate::pipeline::evaluations::Stage;
    if record.x.len() != bounds.len() {
        return Err((
            "x",
            format!("{} values, the run has {} parameters", record.x.len(), bounds.len()),
        ));
    }
    for (j, (&x, &(lo, hi))) in record.x.iter().zip(bounds).enumerate() {
        // The baseline is x = 0 whatever the range.
        let ok = x.is_finite()
            && (record.stage == Stage::Baseline && x == 0.0 || (lo..=hi).contains(&x));
        if !ok {
            return Err(("x", format!("x[{j}] = {x} is outside [{lo}, {hi}]")));
        }
    }
    let finite = |scores: &monorail_study::evaluations::Scores| {
        scores.ob.is_finite() && scores.g.iter().all(|g| g.is_finite())
    };
    match (&record.scores, &record.error) {
        (Some(scores), None) => {
            if !finite(scores) {
                return Err(("scores", "non-finite score".to_owned()));
            }
        }
        (None, Some(_)) => {}
        // An infeasible point: its finished run's scores, and why it is rejected (a margin
        // below zero or undecided).
        (Some(scores), Some(_)) => {
            let violated = scores.margins.is_some_and(|m| m.iter().any(|m| m.is_nan() || *m < 0.0));
            if !(finite(scores) && violated) {
                return Err((
                    "scores",
                    "a record with scores and an error must be infeasible: finite scores and a \
                     violated margin"
                        .to_owned(),
                ));
            }
        }
        (None, None) => {
            return Err(("scores", "a record holds scores, an error or both".to_owned()));
        }
    }
    let order = |s: Stage| match s {
        Stage::Baseline => 0,
        Stage::Sensitivity => 1,
        Stage::Annealing => 2,
    };
    let first_ok = n > 0 || record.stage == Stage::Baseline;
    let order_ok = previous
        .is_none_or(|p| record.stage != Stage::Baseline && order(record.stage) >= order(p.stage));
    if !(first_ok && order_ok) {
        return Err(("stage", format!("{:?} out of order (record {n})", record.stage)));
    }
    Ok(())
}

impl monorail_study::driver::CheckpointSink for CheckpointWriter {
    fn save(&mut self, records: &[EvaluationRecord], state: &OptimiserState) -> Result<(), String> {
        self.write(records, Some(state)).map_err(|err| format!("{err:#}"))
    }

    fn save_records(&mut self, records: &[EvaluationRecord]) -> Result<(), String> {
        self.write(records, None).map_err(|err| format!("{err:#}"))
    }

    fn stop_requested(&self) -> bool {
        CheckpointWriter::stop_requested(self)
    }
}

#[cfg(test)]
mod record_tests {
    use monorail_study::evaluations::{EvaluationRecord, N_CONSTRAINTS, Scores, Stage};

    use super::check_record;

    fn record(scores: Option<Scores>, error: Option<&str>) -> EvaluationRecord {
        EvaluationRecord {
            stage: Stage::Annealing,
            x: vec![0.1, -0.2],
            scores,
            error: error.map(str::to_owned),
        }
    }

    fn scores(margin: f64) -> Scores {
        let mut margins = [0.5; N_CONSTRAINTS];
        margins[2] = margin;
        Scores { g: [0.9, 1.1, 0.6, 1.3], ob: 1.05, margins: Some(margins) }
    }

    /// Written by the checkpoint writer and read back through `read_state` (chunks, digest,
    /// every record checked): a run with infeasible evaluations resumes.
    #[test]
    fn a_checkpoint_with_infeasible_records_reads_back() {
        let dir = std::env::temp_dir().join(format!("monorail-ckpt-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let bounds = [(-0.5, 0.5), (-0.5, 0.5)];
        let records = vec![
            EvaluationRecord {
                stage: Stage::Baseline,
                x: vec![0.0, 0.0],
                scores: Some(scores(0.1)),
                error: None,
            },
            record(Some(scores(-0.107)), Some("outside the constraints: wheel_peak_load")),
            record(None, Some("diverged")),
            record(Some(scores(0.3)), None),
        ];
        let mut writer = super::CheckpointWriter::new(&dir);
        writer.write(&records[..2], None).unwrap();
        writer.write(&records, None).unwrap();
        let (state, read, _) = super::read_state(&dir, &bounds).expect("reads back");
        assert_eq!((state.n_chunks, state.n_records), (2, 4));
        assert_eq!(read.len(), 4);
        assert_eq!(read[1].error.as_deref(), Some("outside the constraints: wheel_peak_load"));
        assert_eq!(read[1].scores.as_ref().map(|s| s.ob), Some(1.05));
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// An infeasible evaluation is recorded with its scores and the reason it is rejected; a
    /// checkpoint holding one must load (the default duty cycle records many).
    #[test]
    fn infeasible_records_pass_and_inconsistent_ones_are_refused() {
        let bounds = [(-0.5, 0.5), (-0.5, 0.5)];
        let baseline = EvaluationRecord {
            stage: Stage::Baseline,
            x: vec![0.0, 0.0],
            scores: Some(scores(0.1)),
            error: None,
        };
        let ok = |r: &EvaluationRecord| check_record(r, 1, Some(&baseline), &bounds);
        assert_eq!(ok(&record(Some(scores(0.1)), None)), Ok(()));
        assert_eq!(ok(&record(None, Some("diverged"))), Ok(()));
        let infeasible = record(Some(scores(-0.107)), Some("outside the constraints: x"));
        assert_eq!(ok(&infeasible), Ok(()));
        let undecided = record(Some(scores(f64::NAN)), Some("outside the constraints: x"));
        assert_eq!(ok(&undecided), Ok(()));
        // Scores and an error, yet every margin satisfied: edited.
        let forged = record(Some(scores(0.2)), Some("outside the constraints: x"));
        assert_eq!(ok(&forged).map_err(|e| e.0), Err("scores"));
        let unconstrained = record(Some(Scores::new([1.0; 4], 1.0)), Some("outside"));
        assert_eq!(ok(&unconstrained).map_err(|e| e.0), Err("scores"));
        assert_eq!(ok(&record(None, None)).map_err(|e| e.0), Err("scores"));
        let mut non_finite = scores(-0.1);
        non_finite.ob = f64::INFINITY;
        assert_eq!(ok(&record(Some(non_finite), Some("x"))).map_err(|e| e.0), Err("scores"));
    }
}
