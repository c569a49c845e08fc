//! Shared helpers of the mechanics tests: running an integrator, peak finding and FFT peaks.

use monorail_dynamics::{
    AirSpringParams, BodyId, BodyParams, BumpStopParams, BushingParams, Characteristic,
    DynamicsError, IntegrateConfig, Integrator, MultibodySystem, OdeSystem, PiecewiseLinear, Rk4,
    Rk4Config, SystemBuilder, TractionRodParams, integrate,
};
use nalgebra::{UnitQuaternion, Vector3};
use rustfft::{FftPlanner, num_complex::Complex};

/// Runs `integrator` on `sys` from `y0` over `[0, t_end_s]`, handing every output point
/// (spacing `output_interval_s`) to `record(sys, t, y)`; returns the final state.
pub fn simulate<S: OdeSystem, I: Integrator>(
    sys: &mut S,
    integrator: &mut I,
    y0: &[f64],
    t_end_s: f64,
    output_interval_s: f64,
    mut record: impl FnMut(&mut S, f64, &[f64]),
) -> Result<Vec<f64>, DynamicsError> {
    let config = IntegrateConfig {
        t_start_s: 0.0,
        t_end_s,
        output_interval_s,
        wall_clock_budget: None,
        max_steps: None,
    };
    integrate(sys, integrator, y0, &config, &mut |s: &mut S, t: f64, y: &[f64]| record(s, t, y))?;
    Ok(integrator.state().to_vec())
}

/// [`simulate`] with the numerics crate's RK4 at a fixed step, output at every step.
pub fn rk4_run<S: OdeSystem>(
    sys: &mut S,
    y0: &[f64],
    step_s: f64,
    n_steps: usize,
    mut record: impl FnMut(&mut S, f64, &[f64]),
) -> Vec<f64> {
    let mut rk4 = Rk4::new(y0.len(), &Rk4Config { step_s }).expect("valid step");
    simulate(sys, &mut rk4, y0, step_s * n_steps as f64, step_s, |s, t, y| record(s, t, y))
        .expect("the run stays finite")
}

/// Local maxima of a uniformly sampled signal, refined by a parabola through the three samples
/// around each: `(time_s, value)`.
pub fn peaks(signal: &[f64], dt_s: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for i in 1..signal.len() - 1 {
        let (a, b, c) = (signal[i - 1], signal[i], signal[i + 1]);
        if b > a && b >= c {
            let denom = a - 2.0 * b + c;
            let shift = if denom != 0.0 { 0.5 * (a - c) / denom } else { 0.0 };
            out.push(((i as f64 + shift) * dt_s, b - 0.25 * (a - c) * shift));
        }
    }
    out
}

/// Frequencies (Hz) of the `n_peaks` largest local maxima of the Hann-windowed amplitude
/// spectrum of `signal` (sampled at `dt_s`), each refined by a parabola through the log
/// magnitudes of the three bins around it (Gaussian interpolation), sorted ascending.
pub fn fft_peak_frequencies_hz(signal: &[f64], dt_s: f64, n_peaks: usize) -> Vec<f64> {
    let n = signal.len();
    let mean = signal.iter().sum::<f64>() / n as f64;
    let mut buffer: Vec<Complex<f64>> = signal
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let hann = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos();
            Complex::new((x - mean) * hann, 0.0)
        })
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buffer);
    let magnitude: Vec<f64> = buffer[..n / 2].iter().map(|c| c.norm()).collect();
    let mut candidates: Vec<(f64, f64)> = Vec::new();
    for k in 2..magnitude.len() - 1 {
        let (a, b, c) = (magnitude[k - 1], magnitude[k], magnitude[k + 1]);
        if b > a && b >= c {
            let (la, lb, lc) = (a.ln(), b.ln(), c.ln());
            let shift = 0.5 * (la - lc) / (la - 2.0 * lb + lc);
            candidates.push(((k as f64 + shift) / (n as f64 * dt_s), b));
        }
    }
    candidates.sort_by(|x, y| y.1.total_cmp(&x.1));
    let mut frequencies: Vec<f64> = candidates.iter().take(n_peaks).map(|c| c.0).collect();
    frequencies.sort_by(f64::total_cmp);
    frequencies
}

/// Relative difference `|a − b| / |b|`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A small suspended vehicle under gravity: a 2 t car body hanging from two 300 kg bogies by
/// four preloaded air springs (one with a nonlinear lateral table), two traction rods and two
/// lateral bump stops; each bogie sits on a preloaded 6-axis bushing to the ground. The nominal
/// pose is near, but not at, static equilibrium. Returns the system and its bodies.
pub fn hanging_car() -> (MultibodySystem, [BodyId; 3]) {
    let mut b = SystemBuilder::new();
    let identity = UnitQuaternion::identity();
    let car = b
        .add_body(BodyParams::new("car", 2000.0, [800.0, 3000.0, 3200.0], Vector3::zeros()))
        .expect("valid car");
    let mut bogies = Vec::new();
    for (k, x) in [4.0, -4.0].into_iter().enumerate() {
        let position = Vector3::new(x, 0.0, 1.5);
        let bogie = b
            .add_body(BodyParams::new(&format!("bogie{k}"), 300.0, [50.0, 80.0, 90.0], position))
            .expect("valid bogie");
        let ground = b
            .add_marker_at(
                BodyId::GROUND,
                &format!("rail{k}"),
                position + Vector3::new(0.1, 0.0, 0.3),
                identity,
            )
            .expect("marker");
        let top = b
            .add_marker_at(
                bogie,
                &format!("wheels{k}"),
                position + Vector3::new(0.1, 0.0, 0.3),
                identity,
            )
            .expect("marker");
        let mut tyres = BushingParams::linear(
            [2e6, 1e6, 3e6],
            [2e3, 1e3, 3e3],
            [4e5, 6e5, 3e5],
            [200.0, 300.0, 100.0],
        );
        // Carries roughly (not exactly) the bogie plus half the car.
        tyres.preload_force_n = Vector3::new(0.0, 0.0, 1300.0 * 9.8);
        b.add_bushing(&format!("tyres{k}"), ground, top, tyres).expect("bushing");
        for (side, y) in [(0, 0.6), (1, -0.6)] {
            let point = Vector3::new(x, y, 1.0);
            let below =
                b.add_marker_at(bogie, &format!("beam{k}{side}"), point, identity).expect("marker");
            let above =
                b.add_marker_at(car, &format!("roof{k}{side}"), point, identity).expect("marker");
            let lateral = if side == 0 {
                Characteristic::Table(
                    PiecewiseLinear::new(&[-0.05, -0.01, 0.01, 0.05], &[-4e3, -1e3, 1e3, 4e3])
                        .expect("table"),
                )
            } else {
                Characteristic::Linear(1.2e5)
            };
            // Air spring from the bogie's beam (i) holding the car (j) up.
            b.add_air_spring(
                &format!("air{k}{side}"),
                below,
                above,
                AirSpringParams {
                    stiffness_n_per_m: [1.5e5.into(), lateral, 4e5.into()],
                    damping_n_s_per_m: [2e3, 3e3, 8e3],
                    rotational_stiffness_nm_per_rad: [0.0; 3],
                    preload_force_n: Vector3::new(0.0, 0.0, 480.0 * 9.8),
                },
            )
            .expect("air spring");
        }
        let rod_bogie = b
            .add_marker_at(bogie, &format!("rod_b{k}"), Vector3::new(x - 0.5, 0.0, 0.9), identity)
            .expect("marker");
        let rod_car = b
            .add_marker_at(car, &format!("rod_c{k}"), Vector3::new(x + 0.5, 0.0, 0.9), identity)
            .expect("marker");
        b.add_traction_rod(
            &format!("rod{k}"),
            rod_bogie,
            rod_car,
            TractionRodParams {
                axial_stiffness_n_per_m: 5e6.into(),
                axial_damping_n_s_per_m: 1e4,
                free_length_m: None,
            },
        )
        .expect("rod");
        let stop_bogie = b
            .add_marker_at(bogie, &format!("stop_b{k}"), Vector3::new(x, 0.0, 0.95), identity)
            .expect("marker");
        let stop_car = b
            .add_marker_at(car, &format!("stop_c{k}"), Vector3::new(x, 0.0, 0.95), identity)
            .expect("marker");
        b.add_bump_stop(
            &format!("stop{k}"),
            stop_bogie,
            stop_car,
            BumpStopParams {
                axis: Vector3::y(),
                gap_m: 0.02,
                stiffness_n_per_m: 2e6.into(),
                damping_n_s_per_m: 1e3,
            },
        )
        .expect("bump stop");
        bogies.push(bogie);
    }
    (b.build().expect("valid system"), [car, bogies[0], bogies[1]])
}
