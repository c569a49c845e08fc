//! Checkpoint files of an optimise run, in `OUT/checkpoint/`, so that `--resume OUT` continues
//! an interrupted run to the same result, bit for bit.
//!
//! Layout (all JSON, each written atomically):
//! - `meta.json`: the caller's context (the resolved config, the vehicle description …), the
//!   selected parameters and the Sobol step's summary. Written once, after the selection.
//! - `records-NNNNNN.json`: the evaluation records in chunks, appended one chunk per
//!   checkpoint (so a long run writes each record once).
//! - `state.json`: the optimiser's complete state ([`OptimiserState`]: the efficient
//!   optimiser's or MSSA's) and how many chunks and records belong to it. Rewritten after each
//!   iteration (efficient) or temperature level (MSSA). A chunk written
//!   just before an interruption but not yet counted here is ignored on resume.
//!
//! Floats round-trip exactly: serde_json is built with `float_roundtrip`, and non-finite values
//! inside the optimiser state use its own string encoding.

use std::path::{Path, PathBuf};

use anyhow::Context;
use monorail_study::driver::OptimiserState;
use serde::{Deserialize, Serialize, de::DeserializeOwned};

use crate::{
    output::{input_error, write_json},
    pipeline::evaluations::EvaluationRecord,
};

/// Version of the layout; other versions are refused.
const VERSION: u32 = 2;

/// `meta.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Meta<C, S> {
    /// Layout version.
    pub(crate) version: u32,
    /// The caller's context.
    pub(crate) context: C,
    /// Indices (into the parameter list) of the parameters the annealing moves.
    pub(crate) selection: Vec<usize>,
    /// The Sobol step's summary, if it ran.
    pub(crate) sensitivity: Option<S>,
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
}

/// Writes the checkpoint files of one run.
#[derive(Debug)]
pub(crate) struct CheckpointWriter {
    dir: PathBuf,
    n_chunks: usize,
    n_records: usize,
}

impl CheckpointWriter {
    /// A writer for `dir` that continues after `n_chunks` chunks holding `n_records` records.
    pub(crate) fn new(dir: &Path, n_chunks: usize, n_records: usize) -> Self {
        Self { dir: dir.to_owned(), n_chunks, n_records }
    }

    /// Writes `meta.json`.
    pub(crate) fn write_meta<C: Serialize, S: Serialize>(
        &self,
        context: &C,
        selection: &[usize],
        sensitivity: Option<&S>,
    ) -> anyhow::Result<()> {
        #[derive(Serialize)]
        struct MetaRef<'a, C, S> {
            version: u32,
            context: &'a C,
            selection: &'a [usize],
            sensitivity: Option<&'a S>,
        }
        write_json(
            &self.dir.join("meta.json"),
            &MetaRef { version: VERSION, context, selection, sensitivity },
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
            self.n_chunks += 1;
            self.n_records = records.len();
        }
        #[derive(Serialize)]
        struct StateRef<'a> {
            version: u32,
            optimiser: Option<&'a OptimiserState>,
            n_chunks: usize,
            n_records: usize,
        }
        write_json(
            &self.dir.join("state.json"),
            &StateRef {
                version: VERSION,
                optimiser,
                n_chunks: self.n_chunks,
                n_records: self.n_records,
            },
        )
    }
}

fn chunk_name(idx: usize) -> String {
    format!("records-{idx:06}.json")
}

fn read_json<T: DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(path)
        .map_err(|err| input_error(format!("--resume: {}: {err}", path.display())))?;
    serde_json::from_str(&text).map_err(|err| {
        input_error(format!("--resume: {}: corrupt checkpoint: {err}", path.display()))
    })
}

/// Reads `meta.json` of the checkpoint in `dir`.
pub(crate) fn read_meta<C: DeserializeOwned, S: DeserializeOwned>(
    dir: &Path,
) -> anyhow::Result<Meta<C, S>> {
    let meta: Meta<C, S> = read_json(&dir.join("meta.json"))?;
    if meta.version != VERSION {
        return Err(input_error(format!(
            "--resume: {}: checkpoint layout version {} (this build reads {VERSION})",
            dir.display(),
            meta.version
        )));
    }
    Ok(meta)
}

/// Reads `state.json` and the records it counts.
pub(crate) fn read_state(dir: &Path) -> anyhow::Result<(State, Vec<EvaluationRecord>)> {
    let state: State = read_json(&dir.join("state.json"))?;
    if state.version != VERSION {
        return Err(input_error(format!(
            "--resume: {}: checkpoint layout version {} (this build reads {VERSION})",
            dir.display(),
            state.version
        )));
    }
    let mut records = Vec::with_capacity(state.n_records);
    for idx in 0..state.n_chunks {
        let chunk: Vec<EvaluationRecord> = read_json(&dir.join(chunk_name(idx)))
            .with_context(|| format!("reading record chunk {idx}"))?;
        records.extend(chunk);
    }
    if records.len() != state.n_records {
        return Err(input_error(format!(
            "--resume: {}: corrupt checkpoint: {} records in {} chunks, state.json says {}",
            dir.display(),
            records.len(),
            state.n_chunks,
            state.n_records
        )));
    }
    Ok((state, records))
}

impl monorail_study::driver::CheckpointSink for CheckpointWriter {
    fn save(&mut self, records: &[EvaluationRecord], state: &OptimiserState) -> Result<(), String> {
        self.write(records, Some(state)).map_err(|err| format!("{err:#}"))
    }
}
