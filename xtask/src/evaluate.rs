//! `cargo xtask evaluate`: the vehicle objective as a black box for any outside optimiser.
//!
//! Reads parameter vectors — JSON lines (`{"front.air_spring.cz": 0.2, …}`, one object per
//! line) or CSV with a header of catalogue names — from a file or standard input, and writes one
//! JSON line per vector: its index, x by name, ob, g₁…g₄ (Eqs. 33–37), each constraint's margin
//! (static deflection limits: limit − value, m; the vehicle's constraints: (limit − value)/limit;
//! negative = violated) and the status (`ok`, `infeasible` or `failed` with
//! the reason). The configuration is the one `optimise` reads (`--config`, `--preset`): the same
//! vehicle, baseline, track seeds (common random numbers) and constraints, so a value here is
//! exactly the value `optimise` would record for the same x. Parameters a vector does not name
//! stay at x = 0 (their baseline value). Vectors are evaluated in parallel and written in input
//! order; the output does not depend on `--threads`.

use std::{
    io::{BufRead, Read, Write as _},
    num::NonZeroUsize,
    path::PathBuf,
};

use anyhow::Context;
use monorail_study::{
    config::DeflectionLimits,
    driver::ScoredModel,
    objective::{CONSTRAINT_NAMES, StaticDeflections, VehicleObjective, static_deflections},
};
use monorail_vehicle::VehicleDescription;
use rayon::prelude::*;
use serde::Serialize;

use crate::{
    optimise::prepare_inputs,
    output::{input_error, write_atomic},
    pipeline::{
        self,
        backend::{Backend, BackendArgs, Scored, Session, VehicleSpec},
        config::PresetArg,
    },
};

/// Flags of `cargo xtask evaluate`.
#[derive(Debug, clap::Args)]
pub(crate) struct EvaluateArgs {
    /// Parameter vectors: a file, or `-` for standard input.
    #[arg(long, value_name = "FILE", default_value = "-")]
    input: PathBuf,
    /// Input format [default: from the file name: `.csv` is CSV, anything else JSON lines].
    #[arg(long, value_enum)]
    format: Option<InputFormat>,
    /// Configuration (TOML, as for `optimise`); fields not set come from the preset.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Preset under the config file [default: the file's `preset`, else quick].
    #[arg(long, value_enum)]
    preset: Option<PresetArg>,
    /// Results: a file (written atomically at the end), or `-` for standard output.
    #[arg(long, value_name = "FILE", default_value = "-")]
    out: PathBuf,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long, value_parser = crate::limits::parse_threads, allow_hyphen_values = true)]
    threads: Option<NonZeroUsize>,
    /// Answer each JSON line of standard input as soon as it arrives (one result line per
    /// input line, flushed), for an optimiser that drives this process interactively.
    #[arg(long, conflicts_with_all = ["input", "out", "format"])]
    stream: bool,
    /// Where the vectors run (threads, or the ranks of an MPI job).
    #[command(flatten)]
    backend: BackendArgs,
}

/// How the vectors are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum InputFormat {
    /// One JSON object per line, keys = catalogue names.
    Jsonl,
    /// A header row of catalogue names, then one row of x values per vector.
    Csv,
}

/// One line of the output.
#[derive(Debug, Serialize)]
struct Evaluated {
    index: usize,
    x: serde_json::Map<String, serde_json::Value>,
    status: &'static str,
    ob: Option<f64>,
    g: Option<[f64; 4]>,
    /// Limit − value of each active constraint, m (negative: violated).
    constraint_margins: serde_json::Map<String, serde_json::Value>,
    error: Option<String>,
}

/// Parses the vectors: (line number, x over the catalogue) per vector; names are catalogue
/// names and must be known; values must be finite and inside the catalogue ranges.
fn parse_vectors(
    text: &str,
    format: InputFormat,
    names: &[String],
    bounds: &[(f64, f64)],
    source: &str,
) -> anyhow::Result<Vec<(usize, Vec<f64>)>> {
    let index_of = |name: &str, line: usize| -> anyhow::Result<usize> {
        names.iter().position(|n| n == name).ok_or_else(|| {
            input_error(format!(
                "{source}: line {line}: `{name}` is not a parameter of the catalogue in use"
            ))
        })
    };
    let check = |x: &mut [f64], idx: usize, value: f64, line: usize| -> anyhow::Result<()> {
        let (lo, hi) = bounds[idx];
        if !value.is_finite() || value < lo || value > hi {
            return Err(input_error(format!(
                "{source}: line {line}: {} = {value} is outside its range [{lo}, {hi}]",
                names[idx]
            )));
        }
        x[idx] = value;
        Ok(())
    };
    let mut out = Vec::new();
    let lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    match format {
        InputFormat::Jsonl => {
            for (line, row) in lines {
                out.push((line, parse_json_line(row, line, names, bounds, source)?));
            }
        }
        InputFormat::Csv => {
            let mut lines = lines;
            let Some((header_line, header)) = lines.next() else {
                return Ok(out);
            };
            let columns: Vec<usize> = header
                .split(',')
                .map(|n| index_of(n.trim(), header_line))
                .collect::<anyhow::Result<_>>()?;
            for (line, row) in lines {
                let fields: Vec<&str> = row.split(',').map(str::trim).collect();
                if fields.len() != columns.len() {
                    return Err(input_error(format!(
                        "{source}: line {line}: {} fields, the header has {}",
                        fields.len(),
                        columns.len()
                    )));
                }
                let mut x = vec![0.0; names.len()];
                for (&idx, field) in columns.iter().zip(&fields) {
                    let value: f64 = field.parse().map_err(|_| {
                        input_error(format!("{source}: line {line}: `{field}` is not a number"))
                    })?;
                    check(&mut x, idx, value, line)?;
                }
                out.push((line, x));
            }
        }
    }
    Ok(out)
}

/// One JSON-lines vector: an object of catalogue names to finite x inside the ranges.
fn parse_json_line(
    row: &str,
    line: usize,
    names: &[String],
    bounds: &[(f64, f64)],
    source: &str,
) -> anyhow::Result<Vec<f64>> {
    let object: serde_json::Map<String, serde_json::Value> = serde_json::from_str(row)
        .map_err(|err| input_error(format!("{source}: line {line}: not a JSON object: {err}")))?;
    let mut x = vec![0.0; names.len()];
    for (name, value) in &object {
        let idx = names.iter().position(|n| n == name).ok_or_else(|| {
            input_error(format!(
                "{source}: line {line}: `{name}` is not a parameter of the catalogue in use"
            ))
        })?;
        let value = value.as_f64().ok_or_else(|| {
            input_error(format!("{source}: line {line}: `{name}` is not a number"))
        })?;
        let (lo, hi) = bounds[idx];
        if !value.is_finite() || value < lo || value > hi {
            return Err(input_error(format!(
                "{source}: line {line}: {name} = {value} is outside its range [{lo}, {hi}]"
            )));
        }
        x[idx] = value;
    }
    Ok(x)
}

/// Reads the input (bounded in size by `--max-input-mib`), from a file or standard input.
fn read_input(path: &std::path::Path) -> anyhow::Result<(String, String)> {
    let max_bytes = crate::limits::get().max_input_bytes;
    if path.as_os_str() == "-" {
        let mut text = String::new();
        std::io::stdin()
            .lock()
            .take(max_bytes.saturating_add(1))
            .read_to_string(&mut text)
            .map_err(|err| input_error(format!("standard input: {err}")))?;
        if (text.len() as u64) > max_bytes {
            return Err(crate::pipeline::input::too_large(
                "standard input",
                text.len() as u64,
                max_bytes,
            ));
        }
        return Ok((text, "standard input".to_owned()));
    }
    Ok((crate::pipeline::input::read_text(path)?, path.display().to_string()))
}

/// The margins (limit − value) of the active static-deflection limits, by config field.
fn margins(
    deflections: &StaticDeflections,
    model_limits: &DeflectionLimits,
) -> serde_json::Map<String, serde_json::Value> {
    let values = [deflections.driving_m, deflections.guide_m, deflections.stable_m];
    model_limits
        .by_kind()
        .into_iter()
        .zip(values)
        .filter_map(|((kind, limit), value)| {
            limit.map(|l| {
                (format!("max_static_deflection_m.{kind}"), serde_json::Value::from(l - value))
            })
        })
        .collect()
}

/// Runs `cargo xtask evaluate`.
pub(crate) fn run(args: EvaluateArgs) -> anyhow::Result<()> {
    let session = Session::start(&args.backend)?;
    if session.is_worker() {
        return session.serve(args.threads, VehicleSpec::build_rows);
    }
    if args.stream && args.backend.backend == Backend::Mpi {
        return Err(input_error(
            "--stream with --backend mpi: a stream answers one vector at a time, so there is \
             no batch to spread over ranks; use --backend threads",
        ));
    }
    let context = prepare_inputs(args.config.as_deref(), args.preset, None)?;
    let config = &context.config;
    let names: Vec<String> = context.parameters.iter().map(|p| p.name.clone()).collect();
    let bounds: Vec<(f64, f64)> = context.parameters.iter().map(|p| (p.x_min, p.x_max)).collect();
    let format = args.format.unwrap_or(
        if args.input.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
            InputFormat::Csv
        } else {
            InputFormat::Jsonl
        },
    );
    let vectors = if args.stream {
        Vec::new()
    } else {
        let (text, source) = read_input(&args.input)?;
        parse_vectors(&text, format, &names, &bounds, &source)?
    };
    let base = VehicleDescription::from_toml_str(&context.vehicle_toml)
        .context("the resolved vehicle description")?;
    let limits = config.constraints.max_static_deflection_m;
    // One row per line, so the stream's size is not known: check one row's cost there.
    let n_rows = if args.stream { 1 } else { vectors.len() };
    crate::limits::check(
        "evaluate",
        &crate::limits::vehicle_runs(
            &base,
            (n_rows * context.track_seeds.len().max(1)) as f64
                * monorail_study::objective::duty_cycle_run_equivalents(
                    &config.objective.scenarios,
                    base.run.duration_s,
                ),
            crate::limits::pool_size(args.threads),
            "the number of input vectors, simulation.duration_s or --threads",
        ),
    )?;
    let (pool, _) = pipeline::thread_pool(args.threads)?;
    let spec = VehicleSpec {
        config: config.clone(),
        vehicle_toml: context.vehicle_toml.clone(),
        names: names.clone(),
        track_seeds: context.track_seeds.clone(),
    }
    .to_bytes()?;
    let results = session.run(&spec, String::new, &pool, |dispatcher| {
        let model =
            VehicleObjective::from_config(base, config, &names, context.track_seeds.clone())?;
        if args.stream {
            return stream(&model, &names, &bounds, limits).map(|()| Vec::new());
        }
        let xs: Vec<&[f64]> = vectors.iter().map(|(_, x)| x.as_slice()).collect();
        Ok(evaluate_all(&Scored::new(&model, dispatcher), &model, &names, &xs, limits))
    })?;
    if args.stream {
        return Ok(());
    }
    let mut text = String::new();
    for r in &results {
        text.push_str(&serde_json::to_string(r).context("serialising a result")?);
        text.push('\n');
    }
    if args.out.as_os_str() == "-" {
        let mut stdout = std::io::stdout().lock();
        stdout.write_all(text.as_bytes()).context("writing standard output")?;
    } else {
        write_atomic(&args.out, text.as_bytes())?;
    }
    Ok(())
}

/// Answers standard input line by line until it closes.
fn stream(
    model: &VehicleObjective,
    names: &[String],
    bounds: &[(f64, f64)],
    limits: DeflectionLimits,
) -> anyhow::Result<()> {
    let stdin = std::io::stdin();
    let mut stdout = std::io::stdout().lock();
    let mut index = 0;
    for (line_idx, line) in stdin.lock().lines().enumerate() {
        let line = line.map_err(|err| input_error(format!("standard input: {err}")))?;
        if line.len() as u64 > crate::limits::get().max_input_bytes {
            return Err(input_error(format!("standard input: line {} is too long", line_idx + 1)));
        }
        // Parse errors of one line are answered on that line; the stream goes on.
        let text = format!("{}{line}", "\n".repeat(line_idx));
        let answer = match parse_vectors(&text, InputFormat::Jsonl, names, bounds, "standard input")
        {
            Ok(vectors) if vectors.is_empty() => continue,
            Ok(vectors) => evaluate_one(model, names, index, &vectors[0].1, limits),
            Err(err) => Evaluated {
                index,
                x: serde_json::Map::new(),
                status: "bad_input",
                ob: None,
                g: None,
                constraint_margins: serde_json::Map::new(),
                error: Some(format!("{err:#}")),
            },
        };
        index += 1;
        let mut text = serde_json::to_string(&answer).context("serialising a result")?;
        text.push('\n');
        stdout.write_all(text.as_bytes()).context("writing standard output")?;
        stdout.flush().context("writing standard output")?;
    }
    Ok(())
}

/// Evaluates one vector (x over the catalogue) with its constraint margins.
fn evaluate_one(
    model: &VehicleObjective,
    names: &[String],
    index: usize,
    x: &[f64],
    limits: DeflectionLimits,
) -> Evaluated {
    let out = static_part(model, names, index, x, limits);
    if out.status != "ok" {
        return out;
    }
    finish(out, model.evaluate(x).map_err(|err| err.to_string()))
}

/// Evaluates every vector: the static deflections on this process, the objective of the
/// vectors that pass them as one batch of `scored` (this pool, or the ranks of an MPI job);
/// results in input order.
fn evaluate_all<M: ScoredModel>(
    scored: &M,
    model: &VehicleObjective,
    names: &[String],
    xs: &[&[f64]],
    limits: DeflectionLimits,
) -> Vec<Evaluated> {
    let mut outs: Vec<Evaluated> = xs
        .par_iter()
        .enumerate()
        .map(|(index, x)| static_part(model, names, index, x, limits))
        .collect();
    let pending: Vec<usize> = (0..outs.len()).filter(|&i| outs[i].status == "ok").collect();
    let rows: Vec<Vec<f64>> = pending.iter().map(|&i| xs[i].to_vec()).collect();
    let scores = scored.evaluate_rows(&rows, false, &|| ());
    for (i, result) in pending.into_iter().zip(scores) {
        let out = std::mem::replace(&mut outs[i], Evaluated::empty(i));
        outs[i] = finish(out, result);
    }
    outs
}

impl Evaluated {
    /// A placeholder line.
    fn empty(index: usize) -> Self {
        Evaluated {
            index,
            x: serde_json::Map::new(),
            status: "ok",
            ob: None,
            g: None,
            constraint_margins: serde_json::Map::new(),
            error: None,
        }
    }
}

/// The line of `x` with the static-deflection margins of the active limits (status `ok`, or
/// `failed` when they cannot be computed: then the objective is not evaluated).
fn static_part(
    model: &VehicleObjective,
    names: &[String],
    index: usize,
    x: &[f64],
    limits: DeflectionLimits,
) -> Evaluated {
    let named: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .zip(x)
        .filter(|(_, v)| **v != 0.0)
        .map(|(n, v)| (n.clone(), serde_json::Value::from(*v)))
        .collect();
    let mut out = Evaluated {
        index,
        x: named,
        status: "ok",
        ob: None,
        g: None,
        constraint_margins: serde_json::Map::new(),
        error: None,
    };
    if limits.any() {
        match model.description_at(x).and_then(|d| static_deflections(&d)) {
            Ok(d) => out.constraint_margins = margins(&d, &limits),
            Err(err) => {
                out.status = "failed";
                out.error = Some(err.to_string());
                return out;
            }
        }
    }
    out
}

/// The line `out` (from [`static_part`]) completed with the objective's `result`.
fn finish(
    mut out: Evaluated,
    result: Result<monorail_study::evaluations::Scores, String>,
) -> Evaluated {
    match result {
        Ok(scores) => {
            out.ob = Some(scores.ob);
            out.g = Some(scores.g);
            for (name, margin) in CONSTRAINT_NAMES.iter().zip(scores.margins.iter().flatten()) {
                out.constraint_margins.insert((*name).to_owned(), serde_json::Value::from(*margin));
            }
            if !scores.feasible()
                || out.constraint_margins.values().any(|m| m.as_f64().is_some_and(|m| m < 0.0))
            {
                out.status = "infeasible";
            }
        }
        Err(err) => {
            out.status = "failed";
            out.error = Some(err);
        }
    }
    out
}
