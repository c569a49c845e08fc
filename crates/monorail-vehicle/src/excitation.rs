//! The guideway a run drives on: the four rails of monorail-track built from the description's
//! [`IrregularityParams`], laid out so the vehicle starts on a flat track.
//!
//! Layout: the grid starts 1 m ahead of the leading wheel's position at t = 0 and the profiles
//! fade in over [`FADE_IN_M`] (monorail-track's raised cosine), so every wheel starts on zero
//! irregularity (the profile is held at its first value, 0, before the grid) and the static
//! equilibrium is exact. The grid reaches past the leading wheel's position at the end of the
//! run plus a margin.
//!
//! Spectra: the family's vertical spectrum on the running surfaces and its alignment spectrum
//! on the side walls, scaled by `running_psd_scale` / `wall_psd_scale` (profiles multiplied by
//! the square root). Coherence: in-phase makes the right rail a copy of the left one, anti-phase
//! its negative, so a symmetric excitation is exactly symmetric. Alignment-and-gauge (side walls
//! of one box girder) shares the left stream as alignment a and takes the right stream, scaled
//! by √`wall_gauge_psd_scale`, as the gauge g: left = a + g/2, right = a − g/2.

use std::sync::Arc;

use rand_xoshiro::SplitMix64;
use rand_xoshiro::rand_core::{Rng, SeedableRng};

use monorail_track::{
    Direction, FraClass, GermanLevel, Guideway, GuidewayConfig, PowerLawPsd, Psd, Rail, RailConfig,
    RailwayPsd, SynthesisMethod, TrackGeometry, WavelengthBand,
};

use crate::error::VehicleError;
use crate::params::{IrregularityParams, PairCoherence, SpectrumFamily};

/// Length of the fade-in of the irregularities ahead of the vehicle, m.
pub const FADE_IN_M: f64 = 10.0;

/// Extra track beyond the last wheel position of a run, m.
const END_MARGIN_M: f64 = 5.0;

/// Builds the four-rail guideway for a run whose leading wheel starts at moving-frame position
/// `x_front_m` and runs at `speed_m_per_s` for `duration_s`.
pub(crate) fn build_guideway(
    irregularity: &IrregularityParams,
    x_front_m: f64,
    speed_m_per_s: f64,
    duration_s: f64,
) -> Result<Arc<Guideway>, VehicleError> {
    let x_start_m = x_front_m + 1.0;
    let x_end_m = x_front_m + speed_m_per_s * duration_s + END_MARGIN_M;
    let length_m = (x_end_m - x_start_m).max(FADE_IN_M + END_MARGIN_M);
    let band = WavelengthBand::new(irregularity.wavelength_min_m, irregularity.wavelength_max_m)?;
    let vertical = spectrum(irregularity.spectrum, Direction::Vertical)?;
    let alignment = spectrum(irregularity.spectrum, Direction::Alignment)?;
    let rail_config = |rail: Rail| RailConfig {
        psd: match rail.direction() {
            Direction::Vertical => vertical.clone(),
            Direction::Alignment => alignment.clone(),
        },
        band,
        method: SynthesisMethod::InverseFft,
    };
    let config = GuidewayConfig {
        x_start_m,
        length_m,
        spacing_m: irregularity.sample_spacing_m,
        seed: irregularity.seed,
        fade_in_m: FADE_IN_M,
        rails: Rail::ALL.map(rail_config),
        geometry: TrackGeometry::Straight,
    };
    let generated = Guideway::generate(&config)?;
    let mut profiles: [Vec<f64>; 4] = Rail::ALL.map(|rail| generated.profile_m(rail));
    // Box-girder walls: the right wall's own stream becomes the gauge irregularity g (its
    // spectrum the walls' alignment one × wall_gauge_psd_scale), the left one the shared
    // alignment a.
    let gauge: Option<Vec<f64>> = (irregularity.wall_coherence == PairCoherence::AlignmentAndGauge)
        .then(|| {
            let factor = (irregularity.wall_gauge_psd_scale * irregularity.wall_psd_scale).sqrt();
            profiles[Rail::RightGuide.index()].iter().map(|v| factor * v).collect()
        });
    let running_factor = irregularity.running_psd_scale.sqrt();
    let wall_factor = irregularity.wall_psd_scale.sqrt();
    for rail in Rail::ALL {
        let factor = match rail.direction() {
            Direction::Vertical => running_factor,
            Direction::Alignment => wall_factor,
        };
        for value in &mut profiles[rail.index()] {
            *value *= factor;
        }
    }
    apply_coherence(
        &mut profiles,
        Rail::LeftRunning,
        Rail::RightRunning,
        irregularity.running_coherence,
    );
    if let Some(gauge) = gauge {
        let alignment = profiles[Rail::LeftGuide.index()].clone();
        for (k, (a, g)) in alignment.iter().zip(&gauge).enumerate() {
            profiles[Rail::LeftGuide.index()][k] = a + 0.5 * g;
            profiles[Rail::RightGuide.index()][k] = a - 0.5 * g;
        }
    } else {
        apply_coherence(
            &mut profiles,
            Rail::LeftGuide,
            Rail::RightGuide,
            irregularity.wall_coherence,
        );
    }
    let guideway = Guideway::from_profiles(
        x_start_m,
        irregularity.sample_spacing_m,
        [&profiles[0], &profiles[1], &profiles[2], &profiles[3]],
    )?;
    Ok(Arc::new(guideway))
}

fn apply_coherence(
    profiles: &mut [Vec<f64>; 4],
    left: Rail,
    right: Rail,
    coherence: PairCoherence,
) {
    let sign = match coherence {
        PairCoherence::Independent | PairCoherence::AlignmentAndGauge => return,
        PairCoherence::InPhase => 1.0,
        PairCoherence::AntiPhase => -1.0,
    };
    let copy: Vec<f64> = profiles[left.index()].iter().map(|v| sign * v).collect();
    profiles[right.index()] = copy;
}

fn spectrum(family: SpectrumFamily, direction: Direction) -> Result<Arc<dyn Psd>, VehicleError> {
    Ok(match family {
        SpectrumFamily::GermanLowInterference => {
            Arc::new(RailwayPsd::german(GermanLevel::LowInterference, direction))
        }
        SpectrumFamily::GermanHighInterference => {
            Arc::new(RailwayPsd::german(GermanLevel::HighInterference, direction))
        }
        SpectrumFamily::FraClass4 => Arc::new(RailwayPsd::fra(FraClass::Four, direction)),
        SpectrumFamily::FraClass5 => Arc::new(RailwayPsd::fra(FraClass::Five, direction)),
        SpectrumFamily::FraClass6 => Arc::new(RailwayPsd::fra(FraClass::Six, direction)),
        SpectrumFamily::PowerLaw { a, beta_rad_per_m, n } => {
            Arc::new(PowerLawPsd::new(a, beta_rad_per_m, n)?)
        }
    })
}

/// The girder joints of the running surfaces (docs/vehicle.md): joints every `spacing_m` from
/// `first_m` (guideway coordinate, m) on; girders 0, 2, 4, … (the first one starting at
/// `first_m`) sit `step_m` higher than the track before the first joint and girders 1, 3, …, so
/// every joint is a step of `step_m`, up or down, smoothed by a raised cosine over `ramp_m`
/// centred on the joint. Both running surfaces carry it; it is added to their irregularity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GirderJoints {
    first_m: f64,
    spacing_m: f64,
    step_m: f64,
    ramp_m: f64,
}

impl GirderJoints {
    /// The joints of `irregularity` for a run whose leading wheel starts at moving-frame
    /// position `x_front_m`: the first joint at the end of the irregularities' fade-in, so
    /// every wheel starts on the level track before it. `None` when the step is zero (off).
    pub(crate) fn new(irregularity: &IrregularityParams, x_front_m: f64) -> Option<GirderJoints> {
        (irregularity.joint_step_m > 0.0).then_some(GirderJoints {
            first_m: x_front_m + 1.0 + FADE_IN_M,
            spacing_m: irregularity.joint_spacing_m,
            step_m: irregularity.joint_step_m,
            ramp_m: irregularity.joint_ramp_m,
        })
    }

    /// Level of girder `n` (girder −1 and before: the track before the first joint), m.
    #[inline]
    fn level_m(&self, n: f64) -> f64 {
        if n >= 0.0 && n % 2.0 == 0.0 { self.step_m } else { 0.0 }
    }

    /// Height (m) and slope of the joint profile at guideway coordinate `x_m`; O(1).
    #[inline]
    pub(crate) fn sample(&self, x_m: f64) -> (f64, f64) {
        // The nearest joint m (between girders m − 1 and m) and the distance from it.
        let m = ((x_m - self.first_m) / self.spacing_m).round();
        let d = x_m - (self.first_m + m * self.spacing_m);
        let half = 0.5 * self.ramp_m;
        if d <= -half {
            return (self.level_m(m - 1.0), 0.0);
        }
        if d >= half {
            return (self.level_m(m), 0.0);
        }
        let before = self.level_m(m - 1.0);
        let rise = self.level_m(m) - before;
        let phase = std::f64::consts::PI * (d + half) / self.ramp_m;
        let value = before + 0.5 * rise * (1.0 - phase.cos());
        let slope = 0.5 * rise * std::f64::consts::PI / self.ramp_m * phase.sin();
        (value, slope)
    }
}

/// Phase φ of the run-out of tyre number `index` (rad, in [0, 2π)): the first output of a
/// SplitMix64 stream at a state made of the irregularity seed and the index (one golden-ratio
/// increment per tyre), so phases are fixed for a seed and differ between tyres.
pub(crate) fn runout_phase_rad(seed: u64, index: usize) -> f64 {
    let state = seed
        .wrapping_add(0x5275_6e4f_7574_0000)
        .wrapping_add((index as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let z = SplitMix64::from_seed(state.to_le_bytes()).next_u64();
    // The top 53 bits as a fraction in [0, 1).
    std::f64::consts::TAU * ((z >> 11) as f64 / (1_u64 << 53) as f64)
}
