//! Resource limits: every command estimates its peak memory and its work from its inputs
//! before it starts, and refuses (exit code 2) a run above the limits, which the user can raise
//! with the global flags `--max-memory-gib`, `--max-work` and `--max-input-mib`. Input files must
//! be regular files no larger than `--max-input-mib`; `--threads` is bounded. The limits and how
//! to raise them are listed in `docs/pipelines.md` ("Limits").

use std::{num::NonZeroUsize, sync::OnceLock};

use crate::output::input_error;

/// Default `--max-memory-gib`: half of a small 8 GiB machine.
pub(crate) const DEFAULT_MAX_MEMORY_GIB: f64 = 4.0;
/// Default `--max-work` (units: see [`Estimate::work`]): about a day of vehicle integration on one core
/// (2·10⁹ steps of ~40 µs), 25× the paper preset's optimise run.
pub(crate) const DEFAULT_MAX_WORK: f64 = 2e9;
/// Default `--max-input-mib`.
pub(crate) const DEFAULT_MAX_INPUT_MIB: f64 = 256.0;
/// Fewest threads `--threads` always accepts as its upper bound (more are allowed on machines
/// with more than a quarter as many cores).
const MIN_THREAD_CAP: usize = 256;

/// Bytes per recorded sample of a vehicle run (all channels: sensor accelerations, tyre,
/// component and body series). Measured: the default vehicle's 20 s run at 200 Hz records
/// 3 601 samples and its resident set grows by about 0.75 MB per simulated second, i.e.
/// ≈ 3 750 B per sample; rounded up.
pub(crate) const BYTES_PER_RECORDED_SAMPLE: f64 = 4_000.0;
/// Bytes per guideway grid point: four rails of f64 profile, their spectra and the FFT buffers
/// (complex, zero-padded to a power of two), ≈ 4 × (8 + 2 × 16 × 2) B; rounded up.
pub(crate) const BYTES_PER_GUIDEWAY_POINT: f64 = 320.0;
/// Fixed memory of a vehicle model besides its record and guideway (matrices, modes), bytes.
pub(crate) const BYTES_PER_VEHICLE_MODEL: f64 = 16.0 * 1024.0 * 1024.0;
/// Bytes per Hz of output rate that a run accumulating its metrics keeps instead of its record
/// (`monorail_vehicle::metrics::run_streamed`): two 30 s blocks of 54 series (3 sensor points ×
/// 2 accelerations, 24 tyres × half-chord and radial load), 54 × 2 × 30 s × 8 B = 25.9 kB per
/// Hz, plus the FFT buffers of one block; rounded up.
pub(crate) const BYTES_PER_STREAMED_RATE_HZ: f64 = 32.0 * 1024.0;
/// Samples of the one chunk of record such a run holds at a time.
pub(crate) const STREAMED_CHUNK_SAMPLES: f64 = 256.0;
/// Characters per value of a CSV the commands write (shortest round-trip float and a comma).
pub(crate) const BYTES_PER_CSV_VALUE: f64 = 24.0;

/// The global limit flags (on every command).
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct LimitArgs {
    /// Refuse a run whose estimated peak memory is above this, GiB.
    #[arg(long, global = true, value_name = "GIB", default_value_t = DEFAULT_MAX_MEMORY_GIB, allow_hyphen_values = true)]
    max_memory_gib: f64,
    /// Refuse a run whose estimated work is above this: vehicle integration steps for the
    /// vehicle commands, test-function evaluations × dimensions for anneal, compare-sa-ga and
    /// sensitivity, grid points × harmonics (or × log₂ points) for track.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_MAX_WORK, allow_hyphen_values = true)]
    max_work: f64,
    /// Refuse input files larger than this, MiB.
    #[arg(long, global = true, value_name = "MIB", default_value_t = DEFAULT_MAX_INPUT_MIB, allow_hyphen_values = true)]
    max_input_mib: f64,
}

/// The limits in force.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limits {
    /// Peak memory, bytes.
    pub(crate) max_memory_bytes: f64,
    /// Work units.
    pub(crate) max_work: f64,
    /// Largest input file, bytes.
    pub(crate) max_input_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_memory_bytes: DEFAULT_MAX_MEMORY_GIB * GIB,
            max_work: DEFAULT_MAX_WORK,
            max_input_bytes: (DEFAULT_MAX_INPUT_MIB * MIB) as u64,
        }
    }
}

const GIB: f64 = 1024.0 * 1024.0 * 1024.0;
const MIB: f64 = 1024.0 * 1024.0;

static LIMITS: OnceLock<Limits> = OnceLock::new();

/// Checks and installs the limit flags (once, from `main`).
pub(crate) fn install(args: &LimitArgs) -> anyhow::Result<()> {
    let positive = |flag: &str, value: f64| {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(input_error(format!("{flag}: must be a positive finite number, got {value}")))
        }
    };
    let limits = Limits {
        max_memory_bytes: positive("--max-memory-gib", args.max_memory_gib)? * GIB,
        max_work: positive("--max-work", args.max_work)?,
        max_input_bytes: (positive("--max-input-mib", args.max_input_mib)? * MIB)
            .min(u64::MAX as f64) as u64,
    };
    let _ = LIMITS.set(limits);
    Ok(())
}

/// The limits in force (the defaults before [`install`], e.g. in unit tests).
pub(crate) fn get() -> Limits {
    LIMITS.get().copied().unwrap_or_default()
}

/// What a run will cost, estimated from its inputs before it starts.
#[derive(Debug, Clone)]
pub(crate) struct Estimate {
    /// Peak memory, bytes.
    pub(crate) memory_bytes: f64,
    /// Work units.
    pub(crate) work: f64,
    /// The work's unit in words ("vehicle integration steps", …).
    pub(crate) work_unit: &'static str,
    /// How the estimate came about, for the message (e.g. "3 runs of 4000 steps").
    pub(crate) detail: String,
    /// What the user can change to shrink the run (flags or fields), for the message.
    pub(crate) knobs: String,
}

/// Refuses (input error, exit code 2) a run whose estimate exceeds the limits in force.
pub(crate) fn check(command: &str, estimate: &Estimate) -> anyhow::Result<()> {
    check_against(command, estimate, &get())
}

/// [`check`] against explicit limits.
pub(crate) fn check_against(
    command: &str,
    estimate: &Estimate,
    limits: &Limits,
) -> anyhow::Result<()> {
    let memory = estimate.memory_bytes;
    if !(memory.is_finite() && memory <= limits.max_memory_bytes) {
        return Err(input_error(format!(
            "{command}: this run needs an estimated {} of memory ({}), above the limit of {}; \
             reduce {} or raise the limit with --max-memory-gib {}",
            human_bytes(memory),
            estimate.detail,
            human_bytes(limits.max_memory_bytes),
            estimate.knobs,
            suggest(memory / GIB),
        )));
    }
    let work = estimate.work;
    if !(work.is_finite() && work <= limits.max_work) {
        return Err(input_error(format!(
            "{command}: this run needs an estimated {work:.3e} {} ({}), above the limit of \
             {:.3e}; reduce {} or raise the limit with --max-work {}",
            estimate.work_unit,
            estimate.detail,
            limits.max_work,
            estimate.knobs,
            suggest(work),
        )));
    }
    tracing::debug!(
        "{command}: estimated {} of memory, {work:.3e} {} ({})",
        human_bytes(memory),
        estimate.work_unit,
        estimate.detail
    );
    Ok(())
}

/// A limit value just above `needed` (two significant digits, rounded up), or "(too large)".
fn suggest(needed: f64) -> String {
    if !needed.is_finite() || needed > 1e300 {
        return "(the estimate is not finite: the input is unbounded)".to_owned();
    }
    let exponent = needed.abs().max(1e-300).log10().floor() as i32 - 1;
    let scale = 10f64.powi(exponent);
    let value = (needed / scale - 1e-9).ceil() * scale;
    if (1e-3..1e6).contains(&value) {
        format!("{}", round_sig(value))
    } else {
        format!("{value:.1e}")
    }
}

fn round_sig(value: f64) -> f64 {
    // Strip binary noise such as 0.30000000000000004.
    format!("{value:.6}").parse().unwrap_or(value)
}

/// Bytes in words (kB … TB, binary multiples).
pub(crate) fn human_bytes(bytes: f64) -> String {
    if !bytes.is_finite() {
        return "an unbounded amount".to_owned();
    }
    let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut value = bytes;
    let mut idx = 0;
    while value >= 1024.0 && idx + 1 < units.len() {
        value /= 1024.0;
        idx += 1;
    }
    if idx + 1 == units.len() && value >= 1024.0 {
        return format!("{bytes:.2e} B");
    }
    format!("{value:.1} {}", units[idx])
}

/// The largest `--threads` accepted: results never depend on the count, so more threads than
/// cores only cost memory and process ids.
pub(crate) fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, NonZeroUsize::get);
    MIN_THREAD_CAP.max(4 * cores)
}

/// clap value parser of every `--threads`: 1 ..= [`max_threads`].
pub(crate) fn parse_threads(text: &str) -> Result<NonZeroUsize, String> {
    let cap = max_threads();
    let n: usize = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a whole number of threads (1 ..= {cap})"))?;
    match NonZeroUsize::new(n) {
        Some(n) if n.get() <= cap => Ok(n),
        _ => Err(format!(
            "{n} threads: must be 1 ..= {cap} (results do not depend on the thread count; this \
             machine has {} cores)",
            std::thread::available_parallelism().map_or(1, NonZeroUsize::get)
        )),
    }
}

/// Estimated cost of vehicle runs of `description`: `n_runs` runs of which `parallel` at once.
pub(crate) fn vehicle_runs(
    description: &monorail_vehicle::VehicleDescription,
    n_runs: f64,
    parallel: usize,
    knobs: &str,
) -> Estimate {
    let run = &description.run;
    let steps = run.duration_s / run.step_s;
    let samples = (run.duration_s - run.transient_s).max(0.0) * run.output_rate_hz;
    let length_m = run.speed_m_per_s * run.duration_s + 200.0;
    let points = length_m / description.irregularity.sample_spacing_m;
    let per_run = samples * BYTES_PER_RECORDED_SAMPLE
        + points * BYTES_PER_GUIDEWAY_POINT
        + BYTES_PER_VEHICLE_MODEL;
    let parallel = (parallel.max(1) as f64).min(n_runs.max(1.0));
    Estimate {
        memory_bytes: per_run * parallel,
        work: steps * n_runs,
        work_unit: "vehicle integration steps",
        detail: format!(
            "{} run(s) of {:.3e} steps (run.duration_s {} s / run.step_s {} s), {:.3e} recorded \
             samples and {:.3e} guideway points ({:.3e} m at {} m) each, {} at once",
            fmt_count(n_runs),
            steps,
            run.duration_s,
            run.step_s,
            samples,
            points,
            length_m,
            description.irregularity.sample_spacing_m,
            parallel
        ),
        knobs: knobs.to_owned(),
    }
}

/// Estimated cost of one vehicle run of `description` whose metrics accumulate as it goes
/// (`simulate` without `--timeseries`): its memory is the guideway, the model, one chunk of
/// record and the accumulators' blocks, independent of the recorded duration, so a long run
/// is bounded by its work (integration steps) and the guideway it runs on.
pub(crate) fn streamed_vehicle_run(
    description: &monorail_vehicle::VehicleDescription,
    knobs: &str,
) -> Estimate {
    let run = &description.run;
    let mut estimate = vehicle_runs(description, 1.0, 1, knobs);
    let samples = (run.duration_s - run.transient_s).max(0.0) * run.output_rate_hz;
    let kept = STREAMED_CHUNK_SAMPLES.min(samples) * BYTES_PER_RECORDED_SAMPLE
        + BYTES_PER_STREAMED_RATE_HZ * run.output_rate_hz;
    estimate.memory_bytes -= samples * BYTES_PER_RECORDED_SAMPLE;
    estimate.memory_bytes += kept;
    estimate.detail.push_str(&format!(
        "; metrics accumulated during the run: {} kept instead of the {} record",
        human_bytes(kept),
        human_bytes(samples * BYTES_PER_RECORDED_SAMPLE)
    ));
    estimate
}

/// A count in words: an integer below 10¹², else scientific.
pub(crate) fn fmt_count(n: f64) -> String {
    if n.is_finite() && n < 1e12 { format!("{}", n.round() as u64) } else { format!("{n:.3e}") }
}

/// The worker threads a pool of `threads` (None: all cores) would have.
pub(crate) fn pool_size(threads: Option<NonZeroUsize>) -> usize {
    threads
        .map(NonZeroUsize::get)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, NonZeroUsize::get))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(memory_bytes: f64, work: f64) -> Estimate {
        Estimate {
            memory_bytes,
            work,
            work_unit: "steps",
            detail: "test".to_owned(),
            knobs: "--duration-s".to_owned(),
        }
    }

    #[test]
    fn limits_refuse_above_and_accept_at_the_limit() {
        let limits = Limits { max_memory_bytes: GIB, max_work: 1e6, max_input_bytes: 1024 };
        assert!(check_against("x", &estimate(GIB, 1e6), &limits).is_ok());
        let err = check_against("x", &estimate(2.5 * GIB, 1.0), &limits).unwrap_err();
        let text = format!("{err:#}");
        assert!(text.contains("2.5 GiB") && text.contains("--max-memory-gib 2.5"), "{text}");
        assert!(crate::output::is_input_error(&err));
        let err = check_against("x", &estimate(1.0, 3.3e7), &limits).unwrap_err();
        assert!(format!("{err:#}").contains("--max-work 3.3e7"), "{err:#}");
        // Non-finite estimates (unbounded inputs) are refused too.
        assert!(check_against("x", &estimate(f64::INFINITY, 1.0), &limits).is_err());
        assert!(check_against("x", &estimate(1.0, f64::NAN), &limits).is_err());
    }

    #[test]
    fn the_default_vehicle_run_is_small_and_a_tiny_step_is_refused() {
        let mut description = monorail_vehicle::VehicleDescription::safege_default();
        let one = vehicle_runs(&description, 1.0, 1, "run.step_s");
        // 20 s at 200 Hz: 3 600 samples × 4 kB ≈ 14 MB, plus the model: well under 100 MB.
        assert!(one.memory_bytes < 100.0 * MIB, "{}", human_bytes(one.memory_bytes));
        assert!(check_against("simulate", &one, &Limits::default()).is_ok());
        description.run.step_s = 1e-9;
        let tiny = vehicle_runs(&description, 1.0, 1, "run.step_s");
        let err = check_against("simulate", &tiny, &Limits::default()).unwrap_err();
        assert!(format!("{err:#}").contains("run.step_s"), "{err:#}");
    }

    #[test]
    fn an_hour_streamed_is_allowed_and_an_hour_with_its_record_is_refused_on_memory() {
        let mut description = monorail_vehicle::VehicleDescription::safege_default();
        description.run.duration_s = 3600.0;
        let kept = vehicle_runs(&description, 1.0, 1, "--duration-s");
        // 3 600 s at 200 Hz × 4 kB: 2.9 GB of record; with the 1.7 GB CSV above 4 GiB.
        assert!(kept.memory_bytes > 2.5 * GIB, "{}", human_bytes(kept.memory_bytes));
        let streamed = streamed_vehicle_run(&description, "--duration-s");
        // The 60 km guideway (1.2·10⁶ points × 320 B ≈ 0.37 GB) dominates; the run's own state
        // is a chunk and the blocks (≈ 7.6 MB at 200 Hz).
        assert!(streamed.memory_bytes < 0.5 * GIB, "{}", human_bytes(streamed.memory_bytes));
        assert!(streamed.memory_bytes > 0.3 * GIB, "{}", human_bytes(streamed.memory_bytes));
        assert!(check_against("simulate", &streamed, &Limits::default()).is_ok());
        assert_eq!(streamed.work, kept.work, "the same integration steps");
        // 10⁹ simulated seconds are still refused: by the guideway's memory, and with memory
        // to spare by the work limit.
        description.run.duration_s = 1e9;
        let endless = streamed_vehicle_run(&description, "--duration-s");
        let err = check_against("simulate", &endless, &Limits::default()).unwrap_err();
        assert!(format!("{err:#}").contains("--max-memory-gib"), "{err:#}");
        let roomy = Limits { max_memory_bytes: f64::MAX, ..Limits::default() };
        let err = check_against("simulate", &endless, &roomy).unwrap_err();
        assert!(format!("{err:#}").contains("--max-work"), "{err:#}");
        // The memory of the streamed state does not grow with the recorded duration.
        let mut short = monorail_vehicle::VehicleDescription::safege_default();
        short.run.duration_s = 120.0;
        let (a, b) = (
            streamed_vehicle_run(&short, "x").memory_bytes,
            vehicle_runs(&short, 1.0, 1, "x").memory_bytes,
        );
        assert!(a < b, "{} vs {}", human_bytes(a), human_bytes(b));
    }

    #[test]
    fn thread_counts_are_bounded() {
        assert!(parse_threads("1").is_ok());
        assert!(parse_threads("0").is_err());
        assert!(parse_threads("100000").unwrap_err().contains("must be 1 ..="));
        assert!(parse_threads("-3").is_err());
    }

    #[test]
    fn suggestions_round_up() {
        assert_eq!(suggest(2.41), "2.5");
        assert_eq!(suggest(3.21e7), "3.3e7");
        assert_eq!(human_bytes(1536.0), "1.5 KiB");
    }
}
