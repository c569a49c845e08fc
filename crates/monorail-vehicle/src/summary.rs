//! The per-run summary another crate uses as constraints: for every tyre its contact loss, peak
//! and r.m.s. radial load and peak deflection against its rating; for every air spring its
//! static lateral shear and the stroke range reached; every stop touched; the load case.
//!
//! Everything follows from a [`RunOutput`] alone (no re-run): [`RunSummary::from_run`], or
//! from its chunks as the run goes: [`SummaryStream`], which keeps per series a few running
//! values (counts, extrema, sums in the whole-record order) and, for the standard deviation of
//! the radial loads, one block of samples ([`BlockedMoments`]): the same summary bit for bit
//! for a record shorter than two blocks (2 × [`monorail_metrics::DEFAULT_BLOCK_S`] = 60 s),
//! beyond which only `std_radial_force_n` (and the unloading ratio from it) moves, by
//! rounding (about n·ε relative).

use monorail_metrics::{BlockedMoments, DEFAULT_BLOCK_S};
use serde::Serialize;

use crate::model::WheelKind;
use crate::params::LoadCase;
use crate::run::{CurvingSeries, RunOutput};

/// One tyre over the recorded part of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TyreSummary {
    /// The tyre's name.
    pub name: String,
    /// Its kind.
    #[serde(serialize_with = "serialize_kind")]
    pub kind: WheelKind,
    /// Fraction of the samples with the tyre off its surface (deflection ≤ 0), 0–1.
    pub contact_loss_fraction: f64,
    /// Radial force at static equilibrium, N.
    pub static_radial_force_n: f64,
    /// Largest radial force, N.
    pub peak_radial_force_n: f64,
    /// Root mean square of the radial force, N.
    pub rms_radial_force_n: f64,
    /// Standard deviation of the radial force about its mean, N: the dynamic load fluctuation.
    pub std_radial_force_n: f64,
    /// Largest radial deflection, m.
    pub peak_deflection_m: f64,
    /// The tyre's rated radial load, N.
    pub rated_load_n: f64,
    /// The tyre's largest admissible deflection, m.
    pub max_deflection_m: f64,
}

impl TyreSummary {
    /// Peak radial force over the rated load (> 1: over its rating).
    pub fn load_ratio(&self) -> f64 {
        self.peak_radial_force_n / self.rated_load_n
    }

    /// Peak deflection over the admissible one (> 1: beyond its limit).
    pub fn deflection_ratio(&self) -> f64 {
        self.peak_deflection_m / self.max_deflection_m
    }

    /// Dynamic unloading ratio 3σ/F₀: three standard deviations of the radial force over its
    /// static load (for a side wheel, its preload). At r the preload covers the fluctuation to
    /// 3σ/r: for a Gaussian load the wheel is off its wall a fraction Φ(−3/r) of the time
    /// (0.13 % at r = 1, 0.8 % at r = 1.25).
    /// A second-moment statistic, it varies far less from one track draw to the next than the
    /// contact-loss fraction, which counts the tail alone. Infinite without a static load.
    pub fn unloading_ratio(&self) -> f64 {
        if self.static_radial_force_n > 0.0 {
            3.0 * self.std_radial_force_n / self.static_radial_force_n
        } else {
            f64::INFINITY
        }
    }
}

fn serialize_kind<S: serde::Serializer>(kind: &WheelKind, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(kind.name())
}

/// One air spring over the recorded part of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AirSpringSummary {
    /// The air spring's name.
    pub name: String,
    /// Vertical force on the bolster at static equilibrium (its static load), N.
    pub static_vertical_force_n: f64,
    /// Lateral force (shear) on the bolster at static equilibrium, N.
    pub static_lateral_shear_n: f64,
    /// |static lateral shear| / |static vertical force|.
    pub static_shear_ratio: f64,
    /// Smallest compression from the levelled height reached (negative: extension), m.
    pub stroke_min_m: f64,
    /// Largest compression from the levelled height reached, m.
    pub stroke_max_m: f64,
}

/// One travel stop over the recorded part of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StopSummary {
    /// The stop's name.
    pub name: String,
    /// Free travel before contact, m.
    pub gap_m: f64,
    /// Largest travel reached, m.
    pub peak_travel_m: f64,
    /// Fraction of the samples in contact, 0–1.
    pub contact_fraction: f64,
    /// Time of the first sample in contact, s (`None`: never touched).
    pub first_contact_time_s: Option<f64>,
    /// Largest elastic contact force (stiffness × penetration), N.
    pub peak_force_n: f64,
}

/// The curving figures of a run on a route (docs/vehicle.md, "Curves"); all over the recorded
/// part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurvingSummary {
    /// Largest |swing| of the car body relative to the track cross-section, rad.
    pub max_abs_swing_rad: f64,
    /// Root mean square of the swing, rad.
    pub rms_swing_rad: f64,
    /// Largest |uncompensated lateral acceleration| in the track plane, m/s².
    pub max_abs_uncompensated_lateral_m_per_s2: f64,
    /// Largest radial load of any guide wheel, N.
    pub guide_peak_radial_force_n: f64,
    /// Largest r.m.s. radial load of any guide wheel, N.
    pub guide_rms_radial_force_n: f64,
    /// Largest contact-loss fraction of any guide wheel, 0–1.
    pub guide_contact_loss_fraction: f64,
    /// Largest radial load of any stable wheel, N.
    pub stable_peak_radial_force_n: f64,
    /// Largest r.m.s. radial load of any stable wheel, N.
    pub stable_rms_radial_force_n: f64,
    /// Largest contact-loss fraction of any stable wheel, 0–1.
    pub stable_contact_loss_fraction: f64,
    /// Largest |slip angle| atan(s_y) of any running tyre, rad.
    pub running_max_abs_slip_angle_rad: f64,
    /// Largest r.m.s. slip angle of any running tyre, rad.
    pub running_rms_slip_angle_rad: f64,
    /// Frictional work of each running tyre, J: ∫(|F_x s_x| + |F_y s_y|)·V dt, the sliding
    /// power of its forces (slip velocity s·V).
    pub running_frictional_work_j: Vec<f64>,
    /// Smallest clearance margin of the car body to the envelope, m (< 0: outside).
    pub min_clearance_margin_m: f64,
    /// Half-width of the envelope, m.
    pub envelope_half_width_m: f64,
    /// Largest |curvature| met, 1/m.
    pub max_abs_curvature_per_m: f64,
    /// Stations covered by the recorded part, m (first, last).
    pub station_range_m: [f64; 2],
    /// Speed of the schedule over the recorded part, m/s (smallest, largest).
    pub speed_range_m_per_s: [f64; 2],
    /// Grade at the car centre over the recorded part (smallest, largest).
    pub grade_range: [f64; 2],
    /// Total motor force at the treads, N (most braking, most driving).
    pub motor_force_range_n: [f64; 2],
    /// Largest |lag| of the car body behind its schedule, m.
    pub max_abs_car_body_lag_m: f64,
}

/// The summary of one run (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// The load case the run carried.
    #[serde(serialize_with = "serialize_load_case")]
    pub load_case: LoadCase,
    /// The 24 tyres, in the run's order.
    pub tyres: Vec<TyreSummary>,
    /// The 4 air springs.
    pub air_springs: Vec<AirSpringSummary>,
    /// The 12 stops.
    pub stops: Vec<StopSummary>,
    /// On a route: the curving figures (`None` on straight track).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub curving: Option<CurvingSummary>,
}

fn serialize_load_case<S: serde::Serializer>(case: &LoadCase, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(case.name())
}

fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

/// Standard deviation about the mean (population form, 1/n), two-pass.
fn std_dev(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt()
}

fn max_of(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

fn min_of(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::INFINITY, f64::min)
}

impl RunSummary {
    /// Summarises `out`.
    pub fn from_run(out: &RunOutput) -> RunSummary {
        let n = out.time_s.len().max(1) as f64;
        let tyres: Vec<TyreSummary> = out
            .tyres
            .iter()
            .map(|t| TyreSummary {
                name: t.name.clone(),
                kind: t.kind,
                contact_loss_fraction: t.deflection_m.iter().filter(|d| **d <= 0.0).count() as f64
                    / n,
                static_radial_force_n: t.static_radial_force_n,
                peak_radial_force_n: max_of(&t.radial_force_n),
                rms_radial_force_n: rms(&t.radial_force_n),
                std_radial_force_n: std_dev(&t.radial_force_n),
                peak_deflection_m: max_of(&t.deflection_m),
                rated_load_n: t.rated_load_n,
                max_deflection_m: t.max_deflection_m,
            })
            .collect();
        let air_springs = out
            .air_springs
            .iter()
            .map(|a| {
                let bump = format!("{}.bump_stop", a.name);
                let stroke = out.stops.iter().find(|s| s.name == bump);
                let [_, fy, fz] = a.static_force_n;
                AirSpringSummary {
                    name: a.name.clone(),
                    static_vertical_force_n: fz,
                    static_lateral_shear_n: fy,
                    static_shear_ratio: if fz != 0.0 { (fy / fz).abs() } else { f64::INFINITY },
                    stroke_min_m: stroke.map_or(f64::NAN, |s| min_of(&s.travel_m)),
                    stroke_max_m: stroke.map_or(f64::NAN, |s| max_of(&s.travel_m)),
                }
            })
            .collect();
        let stops = out
            .stops
            .iter()
            .map(|s| {
                let peak = max_of(&s.travel_m);
                let first = s.travel_m.iter().position(|t| *t > s.gap_m);
                StopSummary {
                    name: s.name.clone(),
                    gap_m: s.gap_m,
                    peak_travel_m: peak,
                    contact_fraction: s.travel_m.iter().filter(|t| **t > s.gap_m).count() as f64
                        / n,
                    first_contact_time_s: first.map(|k| out.time_s[k]),
                    peak_force_n: s.stiffness_n_per_m * (peak - s.gap_m).max(0.0),
                }
            })
            .collect();
        let curving = out.curving.as_ref().map(|c| curving_summary(out, c, &tyres));
        RunSummary { load_case: out.load_case, tyres, air_springs, stops, curving }
    }

    /// The tyres of one kind.
    pub fn tyres_of(&self, kind: WheelKind) -> impl Iterator<Item = &TyreSummary> {
        self.tyres.iter().filter(move |t| t.kind == kind)
    }

    /// Largest dynamic unloading ratio 3σ/F₀ among the tyres of `kind`
    /// ([`TyreSummary::unloading_ratio`]).
    pub fn max_unloading_ratio(&self, kind: WheelKind) -> f64 {
        self.tyres_of(kind).map(TyreSummary::unloading_ratio).fold(0.0, f64::max)
    }

    /// Largest contact-loss fraction among the tyres of `kind`.
    pub fn max_contact_loss(&self, kind: WheelKind) -> f64 {
        self.tyres_of(kind).map(|t| t.contact_loss_fraction).fold(0.0, f64::max)
    }

    /// Largest peak radial force among the tyres of `kind`, N.
    pub fn max_peak_radial_force_n(&self, kind: WheelKind) -> f64 {
        self.tyres_of(kind).map(|t| t.peak_radial_force_n).fold(0.0, f64::max)
    }

    /// Largest static shear ratio among the air springs.
    pub fn max_static_shear_ratio(&self) -> f64 {
        self.air_springs.iter().map(|a| a.static_shear_ratio).fold(0.0, f64::max)
    }

    /// The stops touched during the run.
    pub fn stops_touched(&self) -> impl Iterator<Item = &StopSummary> {
        self.stops.iter().filter(|s| s.first_contact_time_s.is_some())
    }
}

fn curving_summary(out: &RunOutput, c: &CurvingSeries, tyres: &[TyreSummary]) -> CurvingSummary {
    let max_abs = |v: &[f64]| v.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let of_kind = |kind: WheelKind, pick: fn(&TyreSummary) -> f64| {
        tyres.iter().filter(|t| t.kind == kind).map(pick).fold(0.0, f64::max)
    };
    let dt = 1.0 / out.output_rate_hz;
    let mut slip_max: f64 = 0.0;
    let mut slip_rms: f64 = 0.0;
    let mut work = Vec::new();
    for t in out.tyres.iter().filter(|t| t.kind == WheelKind::Driving) {
        let angles: Vec<f64> = t.sy.iter().map(|s| s.atan()).collect();
        slip_max = slip_max.max(max_abs(&angles));
        slip_rms = slip_rms.max(rms(&angles));
        let w: f64 = (0..t.sx.len())
            .map(|k| (t.rolling_force_n[k] * t.sx[k]).abs() + (t.axial_force_n[k] * t.sy[k]).abs())
            .zip(&c.speed_m_per_s)
            .map(|(p, v)| p * v * dt)
            .sum();
        work.push(w);
    }
    CurvingSummary {
        max_abs_swing_rad: max_abs(&c.swing_rad),
        rms_swing_rad: rms(&c.swing_rad),
        max_abs_uncompensated_lateral_m_per_s2: max_abs(&c.uncompensated_lateral_m_per_s2),
        guide_peak_radial_force_n: of_kind(WheelKind::Guide, |t| t.peak_radial_force_n),
        guide_rms_radial_force_n: of_kind(WheelKind::Guide, |t| t.rms_radial_force_n),
        guide_contact_loss_fraction: of_kind(WheelKind::Guide, |t| t.contact_loss_fraction),
        stable_peak_radial_force_n: of_kind(WheelKind::Stable, |t| t.peak_radial_force_n),
        stable_rms_radial_force_n: of_kind(WheelKind::Stable, |t| t.rms_radial_force_n),
        stable_contact_loss_fraction: of_kind(WheelKind::Stable, |t| t.contact_loss_fraction),
        running_max_abs_slip_angle_rad: slip_max,
        running_rms_slip_angle_rad: slip_rms,
        running_frictional_work_j: work,
        min_clearance_margin_m: c.clearance_margin_m.iter().copied().fold(f64::INFINITY, f64::min),
        envelope_half_width_m: c.envelope_half_width_m,
        max_abs_curvature_per_m: max_abs(&c.curvature_per_m),
        station_range_m: [
            c.station_m.first().copied().unwrap_or(f64::NAN),
            c.station_m.last().copied().unwrap_or(f64::NAN),
        ],
        speed_range_m_per_s: range(&c.speed_m_per_s),
        grade_range: range(&c.grade),
        motor_force_range_n: range(&c.motor_force_n),
        max_abs_car_body_lag_m: max_abs(&c.car_body_lag_m),
    }
}

/// (smallest, largest) of `v` (NaN, NaN when empty).
fn range(v: &[f64]) -> [f64; 2] {
    if v.is_empty() {
        return [f64::NAN; 2];
    }
    [
        v.iter().copied().fold(f64::INFINITY, f64::min),
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    ]
}

/// Running figures of one tyre.
#[derive(Debug, Clone)]
struct TyreRunning {
    off_surface: usize,
    peak_radial_force_n: f64,
    sum_sq_radial_force: f64,
    radial_force: BlockedMoments,
    peak_deflection_m: f64,
    /// Running tyres on a route: largest |slip angle|, Σ angle², frictional work, J.
    max_abs_slip_angle_rad: f64,
    sum_sq_slip_angle: f64,
    frictional_work_j: f64,
}

/// Running figures of one stop.
#[derive(Debug, Clone)]
struct StopRunning {
    min_travel_m: f64,
    max_travel_m: f64,
    in_contact: usize,
    first_contact_time_s: Option<f64>,
}

/// Running figures of the curving record.
#[derive(Debug, Clone)]
struct CurvingRunning {
    max_abs_swing_rad: f64,
    sum_sq_swing: f64,
    max_abs_uncompensated: f64,
    min_clearance_margin_m: f64,
    envelope_half_width_m: f64,
    max_abs_curvature_per_m: f64,
    first_station_m: Option<f64>,
    last_station_m: f64,
    speed: [f64; 2],
    grade: [f64; 2],
    motor_force: [f64; 2],
    max_abs_car_body_lag_m: f64,
}

/// The summary of a run accumulated chunk by chunk (module docs): push every chunk of
/// [`crate::VehicleModel::run_chunked`], then [`SummaryStream::finish`].
#[derive(Debug, Clone)]
pub struct SummaryStream {
    /// Names, kinds, ratings and static values: the first chunk with its series emptied.
    layout: RunOutput,
    n: usize,
    tyres: Vec<TyreRunning>,
    stops: Vec<StopRunning>,
    curving: Option<CurvingRunning>,
}

impl SummaryStream {
    /// A stream for the run `first` (a chunk of it, or its output) belongs to.
    pub fn new(first: &RunOutput) -> SummaryStream {
        let mut layout = first.clone();
        layout.clear_series();
        let block = ((DEFAULT_BLOCK_S * first.output_rate_hz).round() as usize).max(1);
        let tyres = first
            .tyres
            .iter()
            .map(|_| TyreRunning {
                off_surface: 0,
                peak_radial_force_n: f64::NEG_INFINITY,
                sum_sq_radial_force: -0.0,
                radial_force: BlockedMoments::new(block),
                peak_deflection_m: f64::NEG_INFINITY,
                max_abs_slip_angle_rad: 0.0,
                sum_sq_slip_angle: -0.0,
                frictional_work_j: -0.0,
            })
            .collect();
        let stops = first
            .stops
            .iter()
            .map(|_| StopRunning {
                min_travel_m: f64::INFINITY,
                max_travel_m: f64::NEG_INFINITY,
                in_contact: 0,
                first_contact_time_s: None,
            })
            .collect();
        let curving = first.curving.as_ref().map(|c| CurvingRunning {
            max_abs_swing_rad: 0.0,
            sum_sq_swing: -0.0,
            max_abs_uncompensated: 0.0,
            min_clearance_margin_m: f64::INFINITY,
            envelope_half_width_m: c.envelope_half_width_m,
            max_abs_curvature_per_m: 0.0,
            first_station_m: None,
            last_station_m: f64::NAN,
            speed: [f64::INFINITY, f64::NEG_INFINITY],
            grade: [f64::INFINITY, f64::NEG_INFINITY],
            motor_force: [f64::INFINITY, f64::NEG_INFINITY],
            max_abs_car_body_lag_m: 0.0,
        });
        SummaryStream { layout, n: 0, tyres, stops, curving }
    }

    /// Values held (the radial-load blocks): bounded by the block length.
    pub fn kept_values(&self) -> usize {
        self.tyres.iter().map(|t| t.radial_force.kept()).sum()
    }

    /// Adds the next chunk of the run.
    pub fn push(&mut self, chunk: &RunOutput) {
        self.n += chunk.time_s.len();
        for (running, t) in self.tyres.iter_mut().zip(&chunk.tyres) {
            running.off_surface += t.deflection_m.iter().filter(|d| **d <= 0.0).count();
            for &f in &t.radial_force_n {
                running.peak_radial_force_n = running.peak_radial_force_n.max(f);
                running.sum_sq_radial_force += f * f;
                running.radial_force.push(f);
            }
            for &d in &t.deflection_m {
                running.peak_deflection_m = running.peak_deflection_m.max(d);
            }
        }
        for ((running, s), info) in self.stops.iter_mut().zip(&chunk.stops).zip(&self.layout.stops)
        {
            for (&travel, &time_s) in s.travel_m.iter().zip(&chunk.time_s) {
                running.min_travel_m = running.min_travel_m.min(travel);
                running.max_travel_m = running.max_travel_m.max(travel);
                if travel > info.gap_m {
                    running.in_contact += 1;
                    running.first_contact_time_s.get_or_insert(time_s);
                }
            }
        }
        let (Some(running), Some(c)) = (self.curving.as_mut(), chunk.curving.as_ref()) else {
            return;
        };
        let dt = 1.0 / chunk.output_rate_hz;
        for (t_running, t) in self.tyres.iter_mut().zip(&chunk.tyres) {
            if t.kind != WheelKind::Driving {
                continue;
            }
            for &s in &t.sy {
                let angle = s.atan();
                t_running.max_abs_slip_angle_rad =
                    t_running.max_abs_slip_angle_rad.max(angle.abs());
                t_running.sum_sq_slip_angle += angle * angle;
            }
            for k in 0..t.sx.len().min(c.speed_m_per_s.len()) {
                let p =
                    (t.rolling_force_n[k] * t.sx[k]).abs() + (t.axial_force_n[k] * t.sy[k]).abs();
                t_running.frictional_work_j += p * c.speed_m_per_s[k] * dt;
            }
        }
        let max_abs =
            |acc: &mut f64, v: &[f64]| *acc = v.iter().map(|x| x.abs()).fold(*acc, f64::max);
        max_abs(&mut running.max_abs_swing_rad, &c.swing_rad);
        running.sum_sq_swing = c.swing_rad.iter().fold(running.sum_sq_swing, |acc, v| acc + v * v);
        max_abs(&mut running.max_abs_uncompensated, &c.uncompensated_lateral_m_per_s2);
        running.min_clearance_margin_m =
            c.clearance_margin_m.iter().copied().fold(running.min_clearance_margin_m, f64::min);
        max_abs(&mut running.max_abs_curvature_per_m, &c.curvature_per_m);
        if let (Some(&first), Some(&last)) = (c.station_m.first(), c.station_m.last()) {
            running.first_station_m.get_or_insert(first);
            running.last_station_m = last;
        }
        let range = |acc: &mut [f64; 2], v: &[f64]| {
            acc[0] = v.iter().copied().fold(acc[0], f64::min);
            acc[1] = v.iter().copied().fold(acc[1], f64::max);
        };
        range(&mut running.speed, &c.speed_m_per_s);
        range(&mut running.grade, &c.grade);
        range(&mut running.motor_force, &c.motor_force_n);
        max_abs(&mut running.max_abs_car_body_lag_m, &c.car_body_lag_m);
    }

    /// The run's summary ([`RunSummary::from_run`] of the whole record; module docs).
    pub fn finish(self) -> RunSummary {
        let n = self.n.max(1) as f64;
        let count = self.n;
        let rms = |sum_sq: f64| if count == 0 { 0.0 } else { (sum_sq / count as f64).sqrt() };
        let tyres: Vec<TyreSummary> = self
            .layout
            .tyres
            .iter()
            .zip(&self.tyres)
            .map(|(t, r)| TyreSummary {
                name: t.name.clone(),
                kind: t.kind,
                contact_loss_fraction: r.off_surface as f64 / n,
                static_radial_force_n: t.static_radial_force_n,
                peak_radial_force_n: r.peak_radial_force_n,
                rms_radial_force_n: rms(r.sum_sq_radial_force),
                std_radial_force_n: r.radial_force.mean_std().1,
                peak_deflection_m: r.peak_deflection_m,
                rated_load_n: t.rated_load_n,
                max_deflection_m: t.max_deflection_m,
            })
            .collect();
        let air_springs = self
            .layout
            .air_springs
            .iter()
            .map(|a| {
                let bump = format!("{}.bump_stop", a.name);
                let stroke =
                    self.layout.stops.iter().position(|s| s.name == bump).map(|k| &self.stops[k]);
                let [_, fy, fz] = a.static_force_n;
                AirSpringSummary {
                    name: a.name.clone(),
                    static_vertical_force_n: fz,
                    static_lateral_shear_n: fy,
                    static_shear_ratio: if fz != 0.0 { (fy / fz).abs() } else { f64::INFINITY },
                    stroke_min_m: stroke.map_or(f64::NAN, |s| s.min_travel_m),
                    stroke_max_m: stroke.map_or(f64::NAN, |s| s.max_travel_m),
                }
            })
            .collect();
        let stops = self
            .layout
            .stops
            .iter()
            .zip(&self.stops)
            .map(|(s, r)| StopSummary {
                name: s.name.clone(),
                gap_m: s.gap_m,
                peak_travel_m: r.max_travel_m,
                contact_fraction: r.in_contact as f64 / n,
                first_contact_time_s: r.first_contact_time_s,
                peak_force_n: s.stiffness_n_per_m * (r.max_travel_m - s.gap_m).max(0.0),
            })
            .collect();
        let curving = self.curving.as_ref().map(|c| {
            let of_kind = |kind: WheelKind, pick: fn(&TyreSummary) -> f64| {
                tyres.iter().filter(|t| t.kind == kind).map(pick).fold(0.0, f64::max)
            };
            let driving = || {
                self.layout
                    .tyres
                    .iter()
                    .zip(&self.tyres)
                    .filter(|(t, _)| t.kind == WheelKind::Driving)
                    .map(|(_, r)| r)
            };
            let empty_range = |r: [f64; 2]| if count == 0 { [f64::NAN; 2] } else { r };
            CurvingSummary {
                max_abs_swing_rad: c.max_abs_swing_rad,
                rms_swing_rad: rms(c.sum_sq_swing),
                max_abs_uncompensated_lateral_m_per_s2: c.max_abs_uncompensated,
                guide_peak_radial_force_n: of_kind(WheelKind::Guide, |t| t.peak_radial_force_n),
                guide_rms_radial_force_n: of_kind(WheelKind::Guide, |t| t.rms_radial_force_n),
                guide_contact_loss_fraction: of_kind(WheelKind::Guide, |t| t.contact_loss_fraction),
                stable_peak_radial_force_n: of_kind(WheelKind::Stable, |t| t.peak_radial_force_n),
                stable_rms_radial_force_n: of_kind(WheelKind::Stable, |t| t.rms_radial_force_n),
                stable_contact_loss_fraction: of_kind(WheelKind::Stable, |t| {
                    t.contact_loss_fraction
                }),
                running_max_abs_slip_angle_rad: driving()
                    .map(|r| r.max_abs_slip_angle_rad)
                    .fold(0.0, f64::max),
                running_rms_slip_angle_rad: driving()
                    .map(|r| rms(r.sum_sq_slip_angle))
                    .fold(0.0, f64::max),
                running_frictional_work_j: driving().map(|r| r.frictional_work_j).collect(),
                min_clearance_margin_m: c.min_clearance_margin_m,
                envelope_half_width_m: c.envelope_half_width_m,
                max_abs_curvature_per_m: c.max_abs_curvature_per_m,
                station_range_m: [c.first_station_m.unwrap_or(f64::NAN), c.last_station_m],
                speed_range_m_per_s: empty_range(c.speed),
                grade_range: empty_range(c.grade),
                motor_force_range_n: empty_range(c.motor_force),
                max_abs_car_body_lag_m: c.max_abs_car_body_lag_m,
            }
        });
        RunSummary { load_case: self.layout.load_case, tyres, air_springs, stops, curving }
    }
}
