//! The ride-comfort analyser: Sperling index per segment and ISO 2631-1 weighted r.m.s., from
//! plain acceleration records, with a reusable FFT plan and caller-owned buffers.

use crate::{
    error::{MetricsError, RecordId},
    iso2631::IsoWeighting,
    lanes,
    record::{AccelerationRecord, check_sample_rate, locate_non_finite},
    report::SensorPointReport,
    spectrum::{SpectralEngine, trend},
    sperling::{
        Detrend, Direction, SperlingConfig, SperlingRating, SperlingReport, frequency_correction,
    },
};

/// Per-line tables of one segment length and sample rate.
#[derive(Debug)]
struct SegmentTables {
    n: usize,
    sample_rate_hz: f64,
    window: Vec<f64>,
    /// First line in the band.
    k_low: usize,
    /// (F(f_k)/f_k)·(2c/N)³ for k = k_low …, lateral and vertical: Σ table·|X_k|³ is Σ A³F/f.
    lateral: Vec<f64>,
    vertical: Vec<f64>,
}

/// Per-line ISO weights of one record length and sample rate.
#[derive(Debug)]
struct IsoTables {
    n: usize,
    sample_rate_hz: f64,
    /// m_k·|W(f_k)|²/n² for k = 0 … n/2, m_k = 1 at k = 0 and k = n/2 (n even), else 2:
    /// Σ table·|X_k|² is the weighted mean square (Parseval).
    wd: Vec<f64>,
    wk: Vec<f64>,
}

/// Computes Sperling indices and ISO 2631-1 weighted r.m.s. values of acceleration records.
///
/// Holds the FFT planner, the current plan, the window and per-line tables, and the complex
/// buffer and scratch: after the first record of a given length and rate, evaluating another
/// allocates nothing (the `_into` methods; [`Self::sperling`] allocates only its report). Keep
/// one analyser per thread and reuse it.
///
/// **Sperling procedure** (GB/T 5599-2019, Eqs. 22–24, docs/method.md §4.1.1): the record is cut
/// into segments of N = round(T·fs) samples (T = `segment_s`, default 5 s) with the configured
/// overlap; each segment has its trend removed, is windowed and transformed; the peak amplitude
/// of line k is A_k = c·2|X_k|/N (|X_k|/N at the Nyquist line; c the window correction); the
/// segment's index is W = K·(Σ A_k³F(f_k)/f_k)^{1/10} over the lines in the band (the L10 sum of
/// W_k = K(A_k³F/f)^{1/10}); the segment values combine per
/// [`crate::SegmentCombination`].
///
/// **ISO 2631-1 r.m.s.**: the whole record, DFT, each line weighted by |W(f_k)| (Wk vertical, Wd
/// lateral), r.m.s. by Parseval. No window and no detrending: W(0) = 0 removes the mean, and the
/// record's own length is its resolution. The result is in m/s² whatever the input unit.
#[derive(Debug)]
pub struct ComfortAnalyser {
    config: SperlingConfig,
    engine: SpectralEngine,
    segment_tables: Option<SegmentTables>,
    iso_tables: Option<IsoTables>,
    power_a: Vec<f64>,
    power_b: Vec<f64>,
}

impl ComfortAnalyser {
    /// An analyser for `config` (validated here).
    pub fn new(config: &SperlingConfig) -> Result<Self, MetricsError> {
        config.validate()?;
        Ok(Self {
            config: *config,
            engine: SpectralEngine::new(),
            segment_tables: None,
            iso_tables: None,
            power_a: Vec::new(),
            power_b: Vec::new(),
        })
    }

    /// The Sperling options in use.
    pub fn config(&self) -> &SperlingConfig {
        &self.config
    }

    /// The Sperling index of one record, in `direction`, with per-segment values and rating.
    pub fn sperling(
        &mut self,
        record: &AccelerationRecord<'_>,
        direction: Direction,
    ) -> Result<SperlingReport, MetricsError> {
        let mut segments = Vec::new();
        let index = self.sperling_into(record, direction, &mut segments)?;
        let tables = self.segment_tables.as_ref().expect("invariant: sperling_into built tables");
        Ok(SperlingReport {
            index,
            rating: SperlingRating::of(index),
            segments,
            segment_samples: tables.n,
            resolution_hz: tables.sample_rate_hz / tables.n as f64,
        })
    }

    /// The Sperling index of one record in `direction`; the per-segment values replace the
    /// contents of `segments` (its capacity is reused).
    pub fn sperling_into(
        &mut self,
        record: &AccelerationRecord<'_>,
        direction: Direction,
        segments: &mut Vec<f64>,
    ) -> Result<f64, MetricsError> {
        let samples = record.samples;
        let rid = RecordId::Acceleration;
        let n_segment = self.prepare_segments(samples.len(), record.sample_rate_hz, rid)?;
        let hop = self.hop(n_segment);
        let n_segments = (samples.len() - n_segment) / hop + 1;
        let unit_scale = record.unit.in_m_per_s2() * self.config.constant.units_per_m_per_s2();
        segments.clear();
        // Pair consecutive segments in one complex FFT; an odd last one pairs with zeros.
        let mut seg_idx = 0;
        while seg_idx < n_segments {
            let first = &samples[seg_idx * hop..seg_idx * hop + n_segment];
            let second = (seg_idx + 1 < n_segments)
                .then(|| &samples[(seg_idx + 1) * hop..(seg_idx + 1) * hop + n_segment]);
            self.transform_segments(first, second);
            let tables = self.segment_tables.as_ref().expect("invariant: prepared");
            let table = match direction {
                Direction::Lateral => &tables.lateral,
                Direction::Vertical => &tables.vertical,
            };
            segments.push(self.index_of(table, &self.power_a, unit_scale));
            if second.is_some() {
                segments.push(self.index_of(table, &self.power_b, unit_scale));
            }
            seg_idx += 2;
        }
        let index = self.config.combination.combine(segments);
        if !index.is_finite() {
            return Err(non_finite_error(&[(samples, rid)]));
        }
        Ok(index)
    }

    /// The ISO 2631-1 weighted r.m.s. of a whole record, m/s².
    pub fn iso2631_rms(
        &mut self,
        record: &AccelerationRecord<'_>,
        weighting: IsoWeighting,
    ) -> Result<f64, MetricsError> {
        let samples = record.samples;
        let rid = RecordId::Acceleration;
        check_sample_rate(record.sample_rate_hz)?;
        if samples.is_empty() {
            return Err(MetricsError::EmptyRecord { record: rid });
        }
        let n = samples.len();
        self.prepare_iso(n, record.sample_rate_hz);
        let buffer = self.engine.input(n);
        for (z, &x) in buffer.iter_mut().zip(samples) {
            *z = rustfft::num_complex::Complex::new(x, 0.0);
        }
        self.engine.transform_pair(n, &mut self.power_a, &mut self.power_b);
        let tables = self.iso_tables.as_ref().expect("invariant: prepared");
        let table = match weighting {
            IsoWeighting::Wk => &tables.wk,
            IsoWeighting::Wd => &tables.wd,
        };
        let mean_square = lanes::dot(table, &self.power_a);
        let rms = mean_square.sqrt() * record.unit.in_m_per_s2();
        if !rms.is_finite() {
            return Err(non_finite_error(&[(samples, rid)]));
        }
        Ok(rms)
    }

    /// Both directions of one sensor point (records in m/s², equal length): Sperling per
    /// segment and combined, and the ISO r.m.s. (Wd lateral, Wk vertical), into `out`. Each
    /// pair of lateral and vertical segments shares one complex FFT.
    pub(crate) fn sensor_point_into(
        &mut self,
        lateral: &[f64],
        vertical: &[f64],
        sample_rate_hz: f64,
        point: usize,
        out: &mut SensorPointReport,
    ) -> Result<(), MetricsError> {
        let rid_lat = RecordId::SensorLateral { point };
        let rid_vert = RecordId::SensorVertical { point };
        if vertical.len() != lateral.len() {
            return Err(MetricsError::LengthMismatch {
                record: rid_vert,
                len: vertical.len(),
                expected: lateral.len(),
            });
        }
        let n = lateral.len();
        let n_segment = self.prepare_segments(n, sample_rate_hz, rid_lat)?;
        let hop = self.hop(n_segment);
        let n_segments = (n - n_segment) / hop + 1;
        let unit_scale = self.config.constant.units_per_m_per_s2();
        out.lateral_segments.clear();
        out.vertical_segments.clear();
        for seg_idx in 0..n_segments {
            let range = seg_idx * hop..seg_idx * hop + n_segment;
            let (lat_w, vert_w) =
                self.segment_pair(&lateral[range.clone()], &vertical[range], unit_scale);
            out.lateral_segments.push(lat_w);
            out.vertical_segments.push(vert_w);
        }
        let (lat_ms, vert_ms) = self.iso_mean_squares(lateral, vertical, sample_rate_hz);
        self.finish_sensor_point(out, lat_ms.sqrt(), vert_ms.sqrt());
        let all_finite = [
            out.lateral_sperling,
            out.vertical_sperling,
            out.lateral_iso2631_wd_rms_m_per_s2,
            out.vertical_iso2631_wk_rms_m_per_s2,
        ]
        .iter()
        .all(|x| x.is_finite());
        if !all_finite {
            return Err(non_finite_error(&[(lateral, rid_lat), (vertical, rid_vert)]));
        }
        Ok(())
    }

    /// The lateral and vertical Sperling index of one segment pair (N samples each, tables
    /// prepared by [`Self::prepare_segments`]); `unit_scale` converts m/s² into the constant's
    /// amplitude unit. The pair shares one complex FFT.
    pub(crate) fn segment_pair(
        &mut self,
        lateral: &[f64],
        vertical: &[f64],
        unit_scale: f64,
    ) -> (f64, f64) {
        self.transform_segments(lateral, Some(vertical));
        let tables = self.segment_tables.as_ref().expect("invariant: prepared");
        (
            self.index_of(&tables.lateral, &self.power_a, unit_scale),
            self.index_of(&tables.vertical, &self.power_b, unit_scale),
        )
    }

    /// The ISO 2631-1 weighted mean squares (Wd lateral, Wk vertical) of one stretch of a
    /// sensor point's record (equal lengths, at least one sample), (m/s²)²: one complex FFT of
    /// the stretch, Parseval.
    pub(crate) fn iso_mean_squares(
        &mut self,
        lateral: &[f64],
        vertical: &[f64],
        sample_rate_hz: f64,
    ) -> (f64, f64) {
        let n = lateral.len();
        self.prepare_iso(n, sample_rate_hz);
        let buffer = self.engine.input(n);
        for ((z, &y), &v) in buffer.iter_mut().zip(lateral).zip(vertical) {
            *z = rustfft::num_complex::Complex::new(y, v);
        }
        self.engine.transform_pair(n, &mut self.power_a, &mut self.power_b);
        let tables = self.iso_tables.as_ref().expect("invariant: prepared");
        (lanes::dot(&tables.wd, &self.power_a), lanes::dot(&tables.wk, &self.power_b))
    }

    /// Fills `out`'s combined indices and ratings from its per-segment values, and its ISO
    /// r.m.s. values.
    pub(crate) fn finish_sensor_point(
        &self,
        out: &mut SensorPointReport,
        lateral_iso_rms_m_per_s2: f64,
        vertical_iso_rms_m_per_s2: f64,
    ) {
        out.lateral_sperling = self.config.combination.combine(&out.lateral_segments);
        out.vertical_sperling = self.config.combination.combine(&out.vertical_segments);
        out.lateral_rating = SperlingRating::of(out.lateral_sperling);
        out.vertical_rating = SperlingRating::of(out.vertical_sperling);
        out.lateral_iso2631_wd_rms_m_per_s2 = lateral_iso_rms_m_per_s2;
        out.vertical_iso2631_wk_rms_m_per_s2 = vertical_iso_rms_m_per_s2;
    }

    /// Validates a record of `n` samples at `sample_rate_hz`, (re)builds the segment tables
    /// if the segment length or rate changed, and returns the segment length N.
    pub(crate) fn prepare_segments(
        &mut self,
        n: usize,
        sample_rate_hz: f64,
        record: RecordId,
    ) -> Result<usize, MetricsError> {
        check_sample_rate(sample_rate_hz)?;
        if n == 0 {
            return Err(MetricsError::EmptyRecord { record });
        }
        let n_segment = match self.config.segment_s {
            Some(segment_s) => (segment_s * sample_rate_hz).round() as usize,
            None => n,
        };
        if n_segment < 2 {
            return Err(MetricsError::InvalidParameter {
                field: "segment_s",
                requirement: "at least two samples long",
                value: self.config.segment_s.unwrap_or(n as f64 / sample_rate_hz),
            });
        }
        if n < n_segment {
            return Err(MetricsError::RecordTooShort {
                record,
                n_samples: n,
                n_required: n_segment,
            });
        }
        let current = self
            .segment_tables
            .as_ref()
            .is_some_and(|t| t.n == n_segment && t.sample_rate_hz == sample_rate_hz);
        if !current {
            self.segment_tables = Some(self.build_segment_tables(n_segment, sample_rate_hz)?);
        }
        let n_half = n_segment / 2 + 1;
        if self.power_a.len() < n_half {
            self.power_a.resize(n_half, 0.0);
            self.power_b.resize(n_half, 0.0);
        }
        Ok(n_segment)
    }

    fn build_segment_tables(
        &self,
        n: usize,
        sample_rate_hz: f64,
    ) -> Result<SegmentTables, MetricsError> {
        let [low_hz, high_hz] = self.config.band_hz;
        let resolution_hz = sample_rate_hz / n as f64;
        let n_half = n / 2;
        // f_k = k·fs/N, evaluated as (k·fs)/N so that a line on a branch edge of F(f) or a band
        // edge (5.9 Hz = 59·500/5000) is the correctly rounded value of that edge.
        let line_hz = |k: usize| k as f64 * sample_rate_hz / n as f64;
        let mut k_low = ((low_hz / resolution_hz).floor() as usize).max(1);
        while k_low <= n_half && line_hz(k_low) < low_hz {
            k_low += 1;
        }
        let mut k_high = ((high_hz / resolution_hz).ceil() as usize).min(n_half);
        while k_high >= k_low && k_high > 0 && line_hz(k_high) > high_hz {
            k_high -= 1;
        }
        if k_high < k_low {
            return Err(MetricsError::EmptyBand {
                low_hz,
                high_hz,
                resolution_hz,
                nyquist_hz: 0.5 * sample_rate_hz,
            });
        }
        let correction = self.config.window.correction();
        let line = |k: usize, direction: Direction| {
            let f = line_hz(k);
            // Peak amplitude of line k: c·2|X_k|/N, or c·|X_k|/N at the Nyquist line.
            let scale =
                if 2 * k == n { correction / n as f64 } else { 2.0 * correction / n as f64 };
            frequency_correction(direction, f) / f * scale * scale * scale
        };
        Ok(SegmentTables {
            n,
            sample_rate_hz,
            window: (0..n).map(|j| self.config.window.coefficient(j, n)).collect(),
            k_low,
            lateral: (k_low..=k_high).map(|k| line(k, Direction::Lateral)).collect(),
            vertical: (k_low..=k_high).map(|k| line(k, Direction::Vertical)).collect(),
        })
    }

    fn prepare_iso(&mut self, n: usize, sample_rate_hz: f64) {
        let current = self
            .iso_tables
            .as_ref()
            .is_some_and(|t| t.n == n && t.sample_rate_hz == sample_rate_hz);
        if !current {
            let n_f = n as f64;
            let line = |k: usize, weighting: IsoWeighting| {
                let multiplicity = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
                let gain = weighting.gain(k as f64 * sample_rate_hz / n_f);
                multiplicity * gain * gain / (n_f * n_f)
            };
            self.iso_tables = Some(IsoTables {
                n,
                sample_rate_hz,
                wd: (0..=n / 2).map(|k| line(k, IsoWeighting::Wd)).collect(),
                wk: (0..=n / 2).map(|k| line(k, IsoWeighting::Wk)).collect(),
            });
        }
        let n_half = n / 2 + 1;
        if self.power_a.len() < n_half {
            self.power_a.resize(n_half, 0.0);
            self.power_b.resize(n_half, 0.0);
        }
    }

    pub(crate) fn hop(&self, n_segment: usize) -> usize {
        ((n_segment as f64 * (1.0 - self.config.overlap)).round() as usize).max(1)
    }

    /// Detrends and windows one or two segments of length N into the FFT buffer and fills
    /// `power_a` (first) and `power_b` (second, or zeros).
    fn transform_segments(&mut self, first: &[f64], second: Option<&[f64]>) {
        let tables = self.segment_tables.as_ref().expect("invariant: prepared");
        let n = tables.n;
        let (linear, active) = match self.config.detrend {
            Detrend::None => (false, false),
            Detrend::Mean => (false, true),
            Detrend::Linear => (true, true),
        };
        let (offset_a, slope_a) = if active { trend(first, linear) } else { (0.0, 0.0) };
        let (offset_b, slope_b) = match second {
            Some(b) if active => trend(b, linear),
            _ => (0.0, 0.0),
        };
        let centre = 0.5 * (n as f64 - 1.0);
        let window = &tables.window;
        let buffer = self.engine.input(n);
        // Iterators instead of indices: no bounds checks, so the loops vectorise.
        match second {
            Some(second) => {
                let inputs = first.iter().zip(second).zip(window);
                for (j, (z, ((&a, &b), &w))) in buffer.iter_mut().zip(inputs).enumerate() {
                    let t = j as f64 - centre;
                    let a = a - offset_a - slope_a * t;
                    let b = b - offset_b - slope_b * t;
                    *z = rustfft::num_complex::Complex::new(w * a, w * b);
                }
            }
            None => {
                for (j, (z, (&a, &w))) in
                    buffer.iter_mut().zip(first.iter().zip(window)).enumerate()
                {
                    let t = j as f64 - centre;
                    *z = rustfft::num_complex::Complex::new(w * (a - offset_a - slope_a * t), 0.0);
                }
            }
        }
        self.engine.transform_pair(n, &mut self.power_a, &mut self.power_b);
    }

    /// W = K·(u³·Σ table_k·P_k^{3/2})^{1/10} of one segment from its one-sided power P_k; `u`
    /// converts the record's unit into the constant's amplitude unit.
    fn index_of(&self, table: &[f64], power: &[f64], unit_scale: f64) -> f64 {
        let tables = self.segment_tables.as_ref().expect("invariant: prepared");
        let lines = &power[tables.k_low..tables.k_low + table.len()];
        let sum: f64 = table.iter().zip(lines).map(|(t, &p)| t * p * p.sqrt()).sum();
        self.config.constant.k() * (unit_scale * unit_scale * unit_scale * sum).powf(0.1)
    }
}

/// The error for a metric that came out non-finite: the first non-finite sample of the given
/// records, or [`MetricsError::InvalidParameter`] on overflow of finite samples.
pub(crate) fn non_finite_error(records: &[(&[f64], RecordId)]) -> MetricsError {
    for &(samples, record) in records {
        if let Err(err) = locate_non_finite(samples, record) {
            return err;
        }
    }
    let largest = records
        .iter()
        .flat_map(|(samples, _)| samples.iter())
        .fold(0.0_f64, |acc, x| acc.max(x.abs()));
    MetricsError::InvalidParameter {
        field: "samples",
        requirement: "small enough for the metric not to overflow",
        value: largest,
    }
}

/// The Sperling index of one record (convenience: builds a [`ComfortAnalyser`] for one call).
pub fn sperling_index(
    record: &AccelerationRecord<'_>,
    direction: Direction,
    config: &SperlingConfig,
) -> Result<SperlingReport, MetricsError> {
    ComfortAnalyser::new(config)?.sperling(record, direction)
}

/// The ISO 2631-1 weighted r.m.s. of one whole record, m/s² (convenience: builds a
/// [`ComfortAnalyser`] for one call).
pub fn iso2631_weighted_rms(
    record: &AccelerationRecord<'_>,
    weighting: IsoWeighting,
) -> Result<f64, MetricsError> {
    ComfortAnalyser::new(&SperlingConfig::gbt_5599_2019())?.iso2631_rms(record, weighting)
}
