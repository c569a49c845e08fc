//! Metrics of a run accumulated as it goes: [`RunAccumulator`] takes a run's records chunk by
//! chunk (consecutive pieces of the [`RunRecord`] that [`crate::MetricsWorkspace`] evaluates
//! whole) and keeps a bounded state instead of the record.
//!
//! # What is kept, and how the result compares with the whole-record evaluation
//!
//! | metric | kept state | result |
//! |---|---|---|
//! | Sperling per segment | the samples of the segment under way (N = round(T·fs)) | bit-identical |
//! | tyre wear, frictional work | eight lane sums and the current 8-sample chunk | bit-identical |
//! | stress r.m.s., peak | the same | bit-identical |
//! | damage-equivalent stress | per axis the rainflow residue ([`RainflowStream`]) and the damage sum | bit-identical |
//! | ISO 2631-1 r.m.s. | the current block of samples | blockwise, see below |
//! | noise p_rms | the current block of contact half-chords | blockwise, see below |
//!
//! The bit-identical metrics do the whole-record evaluation's floating-point operations in the
//! same order: the eight-lane sums are assigned by sample index modulo 8 exactly as the
//! whole-record loops, the samples after the last full group of eight are added after the lanes
//! are combined, the rainflow count reads the same reversals in the same order.
//!
//! Two metrics are not sums over samples and need blocks of the record:
//! - the ISO 2631-1 weighted r.m.s. weights the DFT of the whole record (its resolution is
//!   1/T);
//! - the noise level is the standard deviation of the trapped-air pressure, which the
//!   whole-record evaluation computes through a Chebyshev fit on the record's own range of
//!   contact half-chords.
//!
//! Both are evaluated on consecutive blocks of B = round(`block_s`·fs) samples, the last block
//! taking the remainder (B to 2B − 1 samples); a record shorter than 2B samples is one block,
//! and its results are **bit-identical** to the whole-record evaluation. For longer records:
//! - ISO: the mean square is the length-weighted mean of the blocks' mean squares (Welch's
//!   average of unwindowed, non-overlapping segments): the weighting is applied at the block's
//!   resolution 1/(B/fs) instead of the record's, and each block is treated as periodic. With
//!   the default 30 s blocks the line spacing is 0.033 Hz, fine next to the 0.4 Hz band limit
//!   of Wk and Wd.
//! - noise: each block has its own verified fit (docs of the noise model: within 1e-10 of the
//!   range of q), and the blocks' means and variances combine exactly (Chan, Golub and
//!   LeVeque, "Algorithms for computing the sample variance", Am. Stat. 37, 1983). Both
//!   evaluations are within the fit's tolerance of the exact standard deviation, so they agree
//!   to about 2·10⁻¹⁰ of the pressure's range.
//!
//! `segment_s = None` (the whole record as one Sperling segment) cannot be streamed: the sensor
//! records are then kept whole and evaluated as [`crate::MetricsWorkspace`] does.
//! [`crate::StaticForce::Mean`] needs the whole record before the first r.m.s. term and is not
//! accepted here; give the static force.

use crate::{
    comfort::{ComfortAnalyser, non_finite_error},
    error::{MetricsError, RecordId},
    fatigue::RainflowStream,
    lanes::{LANES, total},
    noise::{FitScratch, PressureModel, ShiftedMoments},
    record::check_sample_rate,
    report::{
        MetricsConfig, PerformanceReport, RunRecord, SensorPointReport, aggregate_sensor_points,
        check_sensor_points, fill_totals,
    },
    stress::{ComponentParams, ComponentReport, StaticForce},
    tyres::{REFERENCE_SOUND_PRESSURE_PA, TyreMetricParams, TyreReport, wear_sample},
};

/// Default block length of the blockwise metrics of an accumulated run, s (module docs): a run
/// recording less than twice this is evaluated in one block, exactly as a whole record.
pub const DEFAULT_BLOCK_S: f64 = 30.0;

/// Mean and population standard deviation of a long series with bounded memory: two passes
/// over each block of `block` values (the last block takes the remainder, `block` to
/// 2·`block` − 1 values), the blocks combined exactly (Chan, Golub and LeVeque, Am. Stat. 37,
/// 1983). A series shorter than two blocks gives bit for bit the two-pass values
/// mean = Σx/n, σ = √(Σ(x − mean)²/n).
#[derive(Debug, Clone)]
pub struct BlockedMoments {
    block: usize,
    buffer: Vec<f64>,
    /// Values folded into (mean, m2) so far, and their mean and Σ(x − mean)².
    n: usize,
    mean: f64,
    m2: f64,
}

impl BlockedMoments {
    /// An empty series with blocks of `block` values (at least 1).
    pub fn new(block: usize) -> Self {
        Self { block: block.max(1), buffer: Vec::new(), n: 0, mean: 0.0, m2: 0.0 }
    }

    /// Adds one value.
    pub fn push(&mut self, x: f64) {
        self.buffer.push(x);
        if self.buffer.len() >= 2 * self.block {
            let (mean, m2) = two_pass(&self.buffer[..self.block]);
            (self.n, self.mean, self.m2) =
                combine(self.n, self.mean, self.m2, self.block, mean, m2);
            self.buffer.drain(..self.block);
        }
    }

    /// Values added.
    pub fn len(&self) -> usize {
        self.n + self.buffer.len()
    }

    /// True if no value was added.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Values held (the current block), at most 2·`block` − 1.
    pub fn kept(&self) -> usize {
        self.buffer.len()
    }

    /// (mean, population standard deviation); (0, 0) when empty.
    pub fn mean_std(&self) -> (f64, f64) {
        if self.buffer.is_empty() && self.n == 0 {
            return (0.0, 0.0);
        }
        let (mean, m2) = two_pass(&self.buffer);
        if self.n == 0 {
            return (mean, (m2 / self.buffer.len() as f64).sqrt());
        }
        let (n, mean, m2) = combine(self.n, self.mean, self.m2, self.buffer.len(), mean, m2);
        (mean, (m2 / n as f64).sqrt())
    }
}

/// (Σx/n, Σ(x − mean)²) by two passes (NaN for an empty slice).
fn two_pass(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    (mean, values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>())
}

/// Combines (count, mean, Σ(x − mean)²) of two sets (Chan, Golub and LeVeque 1983).
fn combine(
    na: usize,
    mean_a: f64,
    m2_a: f64,
    nb: usize,
    mean_b: f64,
    m2_b: f64,
) -> (usize, f64, f64) {
    if na == 0 {
        return (nb, mean_b, m2_b);
    }
    let n = na + nb;
    let (na_f, nb_f, n_f) = (na as f64, nb as f64, n as f64);
    let delta = mean_b - mean_a;
    (n, mean_a + delta * nb_f / n_f, m2_a + m2_b + delta * delta * na_f * nb_f / n_f)
}

/// A record's first non-finite sample at global index `offset + i` of `samples`.
fn locate_at(samples: &[f64], record: RecordId, offset: usize) -> Result<(), MetricsError> {
    match samples.iter().position(|x| !x.is_finite()) {
        Some(i) => {
            Err(MetricsError::NonFiniteSample { record, sample_idx: offset + i, value: samples[i] })
        }
        None => Ok(()),
    }
}

/// One sensor point: the samples of the Sperling segment and the ISO block under way.
#[derive(Debug)]
struct SensorStream {
    point: usize,
    lateral: Vec<f64>,
    vertical: Vec<f64>,
    /// Sample index of `lateral[0]`.
    base: usize,
    /// Samples pushed.
    n: usize,
    /// The next Sperling segment.
    next_segment: usize,
    /// Start of the next ISO block, and the blocks done.
    iso_start: usize,
    iso_blocks: usize,
    /// Σ n_b·(mean square)_b over the ISO blocks done (lateral, vertical).
    iso_weighted: (f64, f64),
    out: SensorPointReport,
}

/// One tyre: lane sums of wear, work and deflection, and the block of half-chords.
#[derive(Debug)]
struct TyreStream {
    params: TyreMetricParams,
    model: PressureModel,
    n: usize,
    /// Wear, work and deflection sums per lane, and the group of eight under way.
    lanes: [[f64; LANES]; 3],
    pending: [[f64; LANES]; 3],
    pending_len: usize,
    half_chords: Vec<f64>,
    /// Sample index of `half_chords[0]`.
    base: usize,
    /// Blocks folded into the pressure moments (count, mean, Σ(q − mean)²).
    noise: (usize, f64, f64),
}

/// One elastic component: lane sums of |F_d|², the peak, and a rainflow count per axis.
#[derive(Debug)]
struct ComponentStream {
    static_force: [f64; 3],
    params: ComponentParams,
    present: [bool; 3],
    n: usize,
    lanes: [f64; LANES],
    pending: [f64; LANES],
    pending_len: usize,
    max_sq: f64,
    rainflow: [RainflowStream; 3],
    damage: [f64; 3],
}

/// The run's layout, fixed by its first chunk.
#[derive(Debug)]
struct Streams {
    sample_rate_hz: f64,
    n_segment: usize,
    hop: usize,
    block: usize,
    whole: bool,
    n: usize,
    sensors: Vec<SensorStream>,
    tyres: Vec<TyreStream>,
    components: Vec<ComponentStream>,
}

/// The metrics of a run fed chunk by chunk (module docs): [`RunAccumulator::push`] each
/// consecutive piece of the run's records, then [`RunAccumulator::finish`] gives the
/// [`PerformanceReport`] that [`crate::MetricsWorkspace::evaluate`] gives for the whole record
/// — bit-identical for a record shorter than two blocks, blockwise for ISO 2631 and noise
/// beyond. The state kept does not grow with the record's length.
#[derive(Debug)]
pub struct RunAccumulator {
    config: MetricsConfig,
    block_s: f64,
    comfort: ComfortAnalyser,
    fit: FitScratch,
    streams: Option<Streams>,
}

impl RunAccumulator {
    /// An accumulator for `config` (validated here) with blocks of [`DEFAULT_BLOCK_S`].
    pub fn new(config: &MetricsConfig) -> Result<Self, MetricsError> {
        Self::with_block_s(config, DEFAULT_BLOCK_S)
    }

    /// An accumulator with blocks of `block_s` seconds (positive and finite).
    pub fn with_block_s(config: &MetricsConfig, block_s: f64) -> Result<Self, MetricsError> {
        crate::record::check_positive("block_s", block_s)?;
        Ok(Self {
            config: *config,
            block_s,
            comfort: ComfortAnalyser::new(&config.sperling)?,
            fit: FitScratch::default(),
            streams: None,
        })
    }

    /// Samples accumulated so far.
    pub fn samples(&self) -> usize {
        self.streams.as_ref().map_or(0, |s| s.n)
    }

    /// Values held in the buffers (sensor samples, half-chords, rainflow reversals): bounded by
    /// the segment and block lengths, whatever the run's length (except with
    /// `segment_s = None`, where the sensor records are kept whole).
    pub fn kept_values(&self) -> usize {
        self.streams.as_ref().map_or(0, |s| {
            s.sensors.iter().map(|p| p.lateral.len() + p.vertical.len()).sum::<usize>()
                + s.tyres.iter().map(|t| t.half_chords.len()).sum::<usize>()
                + s.components
                    .iter()
                    .flat_map(|c| c.rainflow.iter())
                    .map(RainflowStream::residue_len)
                    .sum::<usize>()
        })
    }

    /// Adds the next chunk of the run: every record of `chunk` continues the previous chunk's.
    /// The first chunk fixes the layout (rate, counts, parameters); a later chunk that differs
    /// is [`MetricsError::ChunkMismatch`]. Errors found in a chunk (non-finite samples, an
    /// exhausted trapped volume) are returned here; the accumulator should then be dropped.
    pub fn push(&mut self, chunk: &RunRecord<'_>) -> Result<(), MetricsError> {
        let n_chunk = chunk_length(chunk)?;
        if self.streams.is_none() {
            self.streams = Some(self.layout(chunk)?);
        }
        let streams = self.streams.as_mut().expect("invariant: set above");
        check_layout(streams, chunk)?;
        let offset = streams.n;
        for (stream, record) in streams.sensors.iter_mut().zip(chunk.sensor_points) {
            stream.lateral.extend_from_slice(record.lateral_m_per_s2);
            stream.vertical.extend_from_slice(record.vertical_m_per_s2);
            stream.n += n_chunk;
            if !streams.whole {
                stream.advance(
                    &mut self.comfort,
                    streams.sample_rate_hz,
                    streams.n_segment,
                    streams.hop,
                    streams.block,
                )?;
            }
        }
        for (idx, (stream, record)) in streams.tyres.iter_mut().zip(chunk.tyres).enumerate() {
            stream.push(record, idx, offset, streams.block, &mut self.fit)?;
        }
        let m = self.config.fatigue.basquin_exponent();
        for (idx, (stream, record)) in
            streams.components.iter_mut().zip(chunk.components).enumerate()
        {
            stream.push(record, idx, offset, m)?;
        }
        streams.n += n_chunk;
        Ok(())
    }

    /// The report of everything pushed since the accumulator was made or last finished; the
    /// accumulator is then empty again. A run with no sample is [`MetricsError::EmptyRecord`].
    pub fn finish(&mut self) -> Result<PerformanceReport, MetricsError> {
        let Some(mut streams) = self.streams.take() else {
            return Err(MetricsError::EmptyRecord { record: RecordId::SensorLateral { point: 0 } });
        };
        let mut report = PerformanceReport::empty();
        for stream in &mut streams.sensors {
            stream.finish(&mut self.comfort, streams.sample_rate_hz, streams.whole)?;
            report
                .sensor_points
                .push(std::mem::replace(&mut stream.out, SensorPointReport::empty()));
        }
        aggregate_sensor_points(self.config.sensor_aggregation, &mut report);
        for (idx, stream) in streams.tyres.iter_mut().enumerate() {
            report.tyres.push(stream.finish(idx, &self.config.air, &mut self.fit)?);
        }
        for (idx, stream) in streams.components.iter_mut().enumerate() {
            report.components.push(stream.finish(
                idx,
                streams.sample_rate_hz,
                &self.config.fatigue,
            )?);
        }
        fill_totals(&mut report);
        Ok(report)
    }

    /// The streams of the run `chunk` begins.
    fn layout(&mut self, chunk: &RunRecord<'_>) -> Result<Streams, MetricsError> {
        let rate = chunk.sample_rate_hz;
        check_sample_rate(rate)?;
        check_sensor_points(self.config.sensor_aggregation, chunk.sensor_points.len())?;
        let whole = self.config.sperling.segment_s.is_none();
        let (n_segment, hop) = match self.config.sperling.segment_s {
            Some(segment_s) => {
                let n_segment = (segment_s * rate).round() as usize;
                // The same checks as a whole record of exactly one segment.
                let rid = RecordId::SensorLateral { point: 0 };
                self.comfort.prepare_segments(n_segment.max(2), rate, rid)?;
                if n_segment < 2 {
                    return Err(MetricsError::InvalidParameter {
                        field: "segment_s",
                        requirement: "at least two samples long",
                        value: segment_s,
                    });
                }
                (n_segment, self.comfort.hop(n_segment))
            }
            None => (0, 1),
        };
        let block = ((self.block_s * rate).round() as usize).max(1);
        let sensors = (0..chunk.sensor_points.len())
            .map(|point| SensorStream {
                point,
                lateral: Vec::new(),
                vertical: Vec::new(),
                base: 0,
                n: 0,
                next_segment: 0,
                iso_start: 0,
                iso_blocks: 0,
                iso_weighted: (0.0, 0.0),
                out: SensorPointReport::empty(),
            })
            .collect();
        let air = &self.config.air;
        let tyres = chunk
            .tyres
            .iter()
            .map(|t| TyreStream {
                params: t.params,
                model: PressureModel {
                    radius_m: t.params.radius_m(),
                    width_m: t.params.width_m(),
                    trapped_volume_m3: t.params.trapped_air_volume_m3(),
                    alpha: air.heat_capacity_ratio(),
                },
                n: 0,
                lanes: [[0.0; LANES]; 3],
                pending: [[0.0; LANES]; 3],
                pending_len: 0,
                half_chords: Vec::new(),
                base: 0,
                noise: (0, 0.0, 0.0),
            })
            .collect();
        let components = chunk
            .components
            .iter()
            .enumerate()
            .map(|(idx, c)| {
                let StaticForce::Given(static_force) = c.static_force else {
                    return Err(MetricsError::InvalidParameter {
                        field: "static_force",
                        requirement: "given (StaticForce::Given) for an accumulated run",
                        value: f64::NAN,
                    });
                };
                if let Some(&value) = static_force.iter().find(|f| !f.is_finite()) {
                    return Err(MetricsError::InvalidParameter {
                        field: "static_force",
                        requirement: "finite",
                        value,
                    });
                }
                let present =
                    [!c.force_x_n.is_empty(), !c.force_y_n.is_empty(), !c.force_z_n.is_empty()];
                if !present.iter().any(|p| *p) {
                    return Err(MetricsError::EmptyRecord {
                        record: RecordId::Component { component: idx, field: "force_z_n" },
                    });
                }
                Ok(ComponentStream {
                    static_force,
                    params: c.params,
                    present,
                    n: 0,
                    lanes: [0.0; LANES],
                    pending: [0.0; LANES],
                    pending_len: 0,
                    max_sq: 0.0,
                    rainflow: Default::default(),
                    damage: [0.0; 3],
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Streams {
            sample_rate_hz: rate,
            n_segment,
            hop,
            block,
            whole,
            n: 0,
            sensors,
            tyres,
            components,
        })
    }
}

/// The common length of every record of `chunk` (absent component axes excepted).
fn chunk_length(chunk: &RunRecord<'_>) -> Result<usize, MetricsError> {
    let n = chunk.sensor_points.first().map_or(0, |p| p.lateral_m_per_s2.len());
    let check = |len: usize, record: RecordId| {
        if len == n {
            Ok(())
        } else {
            Err(MetricsError::LengthMismatch { record, len, expected: n })
        }
    };
    for (point, p) in chunk.sensor_points.iter().enumerate() {
        check(p.lateral_m_per_s2.len(), RecordId::SensorLateral { point })?;
        check(p.vertical_m_per_s2.len(), RecordId::SensorVertical { point })?;
    }
    for (tyre, t) in chunk.tyres.iter().enumerate() {
        for (field, samples) in [
            ("radial_deflection_m", t.radial_deflection_m),
            ("fx_n", t.fx_n),
            ("fy_n", t.fy_n),
            ("sx", t.sx),
            ("sy", t.sy),
        ] {
            check(samples.len(), RecordId::Tyre { tyre, field })?;
        }
    }
    for (component, c) in chunk.components.iter().enumerate() {
        for (field, samples) in
            [("force_x_n", c.force_x_n), ("force_y_n", c.force_y_n), ("force_z_n", c.force_z_n)]
        {
            if !samples.is_empty() {
                check(samples.len(), RecordId::Component { component, field })?;
            }
        }
    }
    Ok(n)
}

/// Refuses a chunk that does not continue the run of `streams`.
fn check_layout(streams: &Streams, chunk: &RunRecord<'_>) -> Result<(), MetricsError> {
    let what = if chunk.sample_rate_hz != streams.sample_rate_hz {
        "sample rate"
    } else if chunk.sensor_points.len() != streams.sensors.len() {
        "sensor points"
    } else if chunk.tyres.len() != streams.tyres.len()
        || chunk.tyres.iter().zip(&streams.tyres).any(|(t, s)| t.params != s.params)
    {
        "tyres"
    } else if chunk.components.len() != streams.components.len()
        || chunk.components.iter().zip(&streams.components).any(|(c, s)| {
            c.params != s.params
                || c.static_force != StaticForce::Given(s.static_force)
                || [!c.force_x_n.is_empty(), !c.force_y_n.is_empty(), !c.force_z_n.is_empty()]
                    != s.present
        })
    {
        "elastic components"
    } else {
        return Ok(());
    };
    Err(MetricsError::ChunkMismatch { what })
}

impl SensorStream {
    /// Analyses every Sperling segment and ISO block that the samples now complete and drops
    /// the samples no longer needed.
    fn advance(
        &mut self,
        comfort: &mut ComfortAnalyser,
        rate: f64,
        n_segment: usize,
        hop: usize,
        block: usize,
    ) -> Result<(), MetricsError> {
        let rid_lat = RecordId::SensorLateral { point: self.point };
        let rid_vert = RecordId::SensorVertical { point: self.point };
        let unit_scale = comfort.config().constant.units_per_m_per_s2();
        while self.next_segment * hop + n_segment <= self.n {
            let start = self.next_segment * hop - self.base;
            let range = start..start + n_segment;
            comfort.prepare_segments(n_segment, rate, rid_lat)?;
            let (lat, vert) = comfort.segment_pair(
                &self.lateral[range.clone()],
                &self.vertical[range.clone()],
                unit_scale,
            );
            if !(lat.is_finite() && vert.is_finite()) {
                self.locate(range, rid_lat, rid_vert)?;
            }
            self.out.lateral_segments.push(lat);
            self.out.vertical_segments.push(vert);
            self.next_segment += 1;
        }
        while self.n - self.iso_start >= 2 * block {
            let start = self.iso_start - self.base;
            self.iso_block(comfort, start..start + block, rate)?;
        }
        // Drop what neither the next segment nor the next block needs, at most once a hop or
        // a block: the buffer stays within 2B + one chunk + min(hop, B) samples.
        let keep_from = (self.next_segment * hop).min(self.iso_start);
        if keep_from - self.base >= hop.min(block) {
            let drop = keep_from - self.base;
            self.lateral.drain(..drop);
            self.vertical.drain(..drop);
            self.base = keep_from;
        }
        Ok(())
    }

    /// The ISO mean squares of the buffered samples `range`, folded into the sums.
    fn iso_block(
        &mut self,
        comfort: &mut ComfortAnalyser,
        range: std::ops::Range<usize>,
        rate: f64,
    ) -> Result<(f64, f64), MetricsError> {
        let (lat_ms, vert_ms) = comfort.iso_mean_squares(
            &self.lateral[range.clone()],
            &self.vertical[range.clone()],
            rate,
        );
        if !(lat_ms.is_finite() && vert_ms.is_finite()) {
            let rid_lat = RecordId::SensorLateral { point: self.point };
            let rid_vert = RecordId::SensorVertical { point: self.point };
            self.locate(range.clone(), rid_lat, rid_vert)?;
        }
        let n_b = range.len() as f64;
        self.iso_weighted.0 += n_b * lat_ms;
        self.iso_weighted.1 += n_b * vert_ms;
        self.iso_blocks += 1;
        self.iso_start += range.len();
        Ok((lat_ms, vert_ms))
    }

    /// The first non-finite sample of the buffered `range` (lateral first), else the overflow
    /// error.
    fn locate(
        &self,
        range: std::ops::Range<usize>,
        rid_lat: RecordId,
        rid_vert: RecordId,
    ) -> Result<(), MetricsError> {
        let offset = self.base + range.start;
        locate_at(&self.lateral[range.clone()], rid_lat, offset)?;
        locate_at(&self.vertical[range], rid_vert, offset)?;
        Err(non_finite_error(&[]))
    }

    /// Completes the report: the record's own checks, the last ISO block, the combination.
    fn finish(
        &mut self,
        comfort: &mut ComfortAnalyser,
        rate: f64,
        whole: bool,
    ) -> Result<(), MetricsError> {
        if whole {
            let (lateral, vertical) =
                (std::mem::take(&mut self.lateral), std::mem::take(&mut self.vertical));
            return comfort.sensor_point_into(&lateral, &vertical, rate, self.point, &mut self.out);
        }
        let rid_lat = RecordId::SensorLateral { point: self.point };
        // A record shorter than one segment fails as a whole record does.
        comfort.prepare_segments(self.n, rate, rid_lat)?;
        let start = self.iso_start - self.base;
        let end = self.lateral.len();
        let (lat_ms, vert_ms) = if self.iso_blocks == 0 {
            self.iso_block(comfort, start..end, rate)?
        } else {
            self.iso_block(comfort, start..end, rate)?;
            let n = self.n as f64;
            (self.iso_weighted.0 / n, self.iso_weighted.1 / n)
        };
        comfort.finish_sensor_point(&mut self.out, lat_ms.sqrt(), vert_ms.sqrt());
        let out = &self.out;
        if !(out.lateral_sperling.is_finite() && out.vertical_sperling.is_finite()) {
            return Err(non_finite_error(&[]));
        }
        Ok(())
    }
}

impl TyreStream {
    /// Adds one chunk of the tyre's records (`offset`: index of its first sample).
    fn push(
        &mut self,
        record: &crate::tyres::TyreRecord<'_>,
        tyre: usize,
        offset: usize,
        block: usize,
        fit: &mut FitScratch,
    ) -> Result<(), MetricsError> {
        let (radius, width) = (self.params.radius_m(), self.params.width_m());
        let inv_two_width = 0.5 / width;
        let (delta, fx, fy, sx, sy) =
            (record.radial_deflection_m, record.fx_n, record.fy_n, record.sx, record.sy);
        for i in 0..delta.len() {
            let (wear, area) = wear_sample(radius, width, delta[i], fx[i], sx[i], fy[i], sy[i]);
            let work = (fx[i] * sx[i]).abs() + (fy[i] * sy[i]).abs();
            let l = self.pending_len;
            self.pending[0][l] = wear;
            self.pending[1][l] = if area > 0.0 { work } else { 0.0 };
            self.pending[2][l] = delta[i];
            self.pending_len += 1;
            if self.pending_len == LANES {
                for (lanes, pending) in self.lanes.iter_mut().zip(&self.pending) {
                    for l in 0..LANES {
                        lanes[l] += pending[l];
                    }
                }
                self.pending_len = 0;
            }
            self.half_chords.push(area * inv_two_width);
        }
        self.n += delta.len();
        let finite = self.lanes.iter().chain(&self.pending).flatten().all(|x| x.is_finite());
        if !finite {
            for (field, samples) in
                [("radial_deflection_m", delta), ("fx_n", fx), ("fy_n", fy), ("sx", sx), ("sy", sy)]
            {
                locate_at(samples, RecordId::Tyre { tyre, field }, offset)?;
            }
            return Err(non_finite_error(&[]));
        }
        while self.half_chords.len() >= 2 * block {
            self.fold_block(block, tyre, fit, false)?;
        }
        Ok(())
    }

    /// Folds the first `len` buffered half-chords into the pressure moments.
    fn fold_block(
        &mut self,
        len: usize,
        tyre: usize,
        fit: &mut FitScratch,
        exact: bool,
    ) -> Result<(), MetricsError> {
        let block = &self.half_chords[..len];
        let (lo, hi) = self.range(block, tyre)?;
        let moments: ShiftedMoments = self.model.excess_moments(block, lo, hi, fit, exact);
        let (n, mean, m2) = self.noise;
        self.noise = combine(n, mean, m2, len, moments.mean(), moments.variance() * len as f64);
        self.half_chords.drain(..len);
        self.base += len;
        Ok(())
    }

    /// (smallest, largest) half-chord of `block`, and the check that its largest swept volume
    /// stays below the trapped one.
    fn range(&self, block: &[f64], tyre: usize) -> Result<(f64, f64), MetricsError> {
        let mut lo = f64::INFINITY;
        let mut hi = 0.0_f64;
        for &a in block {
            lo = lo.min(a);
            hi = hi.max(a);
        }
        if self.model.volume_fraction(hi) >= 1.0 {
            let i = block.iter().position(|&a| self.model.volume_fraction(a) >= 1.0).unwrap_or(0);
            let trapped = self.model.trapped_volume_m3;
            return Err(MetricsError::TrappedVolumeExhausted {
                tyre,
                sample_idx: self.base + i,
                swept_volume_m3: self.model.volume_fraction(block[i]) * trapped,
                trapped_volume_m3: trapped,
            });
        }
        Ok((lo, hi))
    }

    /// The tyre's report (as [`crate::tyres::tyre_metrics`] of the whole record).
    fn finish(
        &mut self,
        tyre: usize,
        air: &crate::tyres::AirParams,
        fit: &mut FitScratch,
    ) -> Result<TyreReport, MetricsError> {
        if self.n == 0 {
            return Err(MetricsError::EmptyRecord {
                record: RecordId::Tyre { tyre, field: "radial_deflection_m" },
            });
        }
        let sums: Vec<f64> = self
            .lanes
            .iter()
            .zip(&self.pending)
            .map(|(lanes, pending)| {
                let mut sum = total(lanes);
                for value in &pending[..self.pending_len] {
                    sum += value;
                }
                sum
            })
            .collect();
        let (radius, width) = (self.params.radius_m(), self.params.width_m());
        let n = self.n as f64;
        let wear_index_n_per_m2 = sums[0] / n;
        let frictional_work_per_distance_n = sums[1] / n;
        let tread_wear_rate_n_per_m2 =
            frictional_work_per_distance_n / (std::f64::consts::TAU * radius * width);
        if !(wear_index_n_per_m2.is_finite()
            && frictional_work_per_distance_n.is_finite()
            && sums[2].is_finite())
        {
            return Err(non_finite_error(&[]));
        }
        let excess_std = if self.noise.0 == 0 {
            // One block: exactly the whole-record evaluation.
            let (lo, hi) = self.range(&self.half_chords, tyre)?;
            self.model.excess_std(&self.half_chords, lo, hi, fit, false)
        } else {
            let len = self.half_chords.len();
            self.fold_block(len, tyre, fit, false)?;
            let (n, _, m2) = self.noise;
            (m2 / n as f64).max(0.0).sqrt()
        };
        self.half_chords = Vec::new();
        let acoustic_pressure_rms_pa = air.ambient_pressure_pa() * excess_std;
        let noise_level_db = 20.0
            * (acoustic_pressure_rms_pa.max(REFERENCE_SOUND_PRESSURE_PA)
                / REFERENCE_SOUND_PRESSURE_PA)
                .log10();
        Ok(TyreReport {
            wear_index_n_per_m2,
            frictional_work_per_distance_n,
            tread_wear_rate_n_per_m2,
            noise_level_db,
            acoustic_pressure_rms_pa,
        })
    }
}

impl ComponentStream {
    /// Adds one chunk of the component's force record (`offset`: index of its first sample).
    fn push(
        &mut self,
        record: &crate::stress::ComponentRecord<'_>,
        component: usize,
        offset: usize,
        basquin_exponent: f64,
    ) -> Result<(), MetricsError> {
        let axes = [record.force_x_n, record.force_y_n, record.force_z_n];
        let n_chunk = axes.iter().map(|a| a.len()).max().unwrap_or(0);
        let [sx, sy, sz] = self.static_force;
        let at = |axis: &[f64], i: usize| if axis.is_empty() { 0.0 } else { axis[i] };
        for i in 0..n_chunk {
            let (dx, dy, dz) = (at(axes[0], i) - sx, at(axes[1], i) - sy, at(axes[2], i) - sz);
            let r2 = dx * dx + dy * dy + dz * dz;
            self.pending[self.pending_len] = r2;
            self.pending_len += 1;
            if self.pending_len == LANES {
                for l in 0..LANES {
                    self.lanes[l] += self.pending[l];
                }
                self.pending_len = 0;
            }
            self.max_sq = if r2 > self.max_sq { r2 } else { self.max_sq };
        }
        for ((axis, counter), damage) in axes.iter().zip(&mut self.rainflow).zip(&mut self.damage) {
            for &x in axis.iter() {
                counter.push(x, &mut |c| *damage += c.count * c.range.powf(basquin_exponent));
            }
        }
        self.n += n_chunk;
        let finite = self.lanes.iter().chain(&self.pending).all(|x| x.is_finite())
            && self.damage.iter().all(|d| d.is_finite());
        if !finite {
            for (field, samples) in
                [("force_x_n", axes[0]), ("force_y_n", axes[1]), ("force_z_n", axes[2])]
            {
                locate_at(samples, RecordId::Component { component, field }, offset)?;
            }
            return Err(non_finite_error(&[]));
        }
        Ok(())
    }

    /// The component's report (as [`crate::stress::component_stress`] of the whole record).
    fn finish(
        &mut self,
        component: usize,
        sample_rate_hz: f64,
        fatigue: &crate::fatigue::FatigueParams,
    ) -> Result<ComponentReport, MetricsError> {
        if self.n == 0 {
            return Err(MetricsError::EmptyRecord {
                record: RecordId::Component { component, field: "force_z_n" },
            });
        }
        let mut sum_sq = total(&self.lanes);
        for value in &self.pending[..self.pending_len] {
            sum_sq += value;
        }
        let m = fatigue.basquin_exponent();
        for ((counter, damage), present) in
            self.rainflow.iter_mut().zip(&mut self.damage).zip(self.present)
        {
            if present {
                counter.finish(&mut |c| *damage += c.count * c.range.powf(m));
            }
        }
        let damage_sum: f64 =
            self.damage.iter().zip(self.present).filter(|(_, p)| *p).map(|(d, _)| *d).sum();
        let n_f = self.n as f64;
        let area = self.params.cross_section_area_m2();
        let equivalent_force_n = fatigue.equivalent_range(damage_sum, n_f / sample_rate_hz);
        let report = ComponentReport {
            stress_rms_pa: (sum_sq / n_f).sqrt() / area,
            stress_peak_pa: self.max_sq.sqrt() / area,
            stress_damage_equivalent_pa: equivalent_force_n / area,
        };
        if !(report.stress_rms_pa.is_finite()
            && report.stress_peak_pa.is_finite()
            && report.stress_damage_equivalent_pa.is_finite())
        {
            return Err(non_finite_error(&[]));
        }
        Ok(report)
    }
}
