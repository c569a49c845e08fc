//! The suspension layout, the box-girder walls, the load cases, the travel stops and the run
//! summary (docs/vehicle.md "Hanger layout", "Side walls", "Load cases", "Limits"): each with a
//! hand check.

use monorail_dynamics::{STANDARD_GRAVITY_M_PER_S2, Wrench};
use monorail_track::Rail;
use monorail_vehicle::{
    LoadCase, PairCoherence, RunSummary, VehicleDescription, VehicleModel, WheelKind, run_case,
};

fn description(case: LoadCase) -> VehicleDescription {
    let mut d = VehicleDescription::safege_default();
    d.vehicle.payload.load_case = case;
    d
}

#[test]
fn spanning_hanger_balances_the_air_springs_about_the_pin_without_static_shear() {
    for case in [LoadCase::Aw0, LoadCase::Aw3] {
        let d = description(case);
        let mut model = VehicleModel::new(&d).expect("model");
        let eq = model.settle().expect("equilibrium");
        let v = &d.vehicle;
        // Hand check: the air springs carry car body (with passengers) and bolsters; the car is
        // symmetric, so each carries a quarter: AW0 (11 000 + 1 000) g / 4 = 29 420 N.
        let hung_n = (v.loaded_car_body().mass_kg + 2.0 * v.bogie.bolster.mass_kg)
            * STANDARD_GRAVITY_M_PER_S2;
        for info in model.air_springs() {
            let [_, fy, fz] = model.component_force_n(info, &eq.state);
            // (1e-5: the force includes K·d of the spring's sub-micrometre residual deflection
            // — the pin and centre mount deflect under load — besides the preload.)
            assert!((fz / (0.25 * hung_n) - 1.0).abs() < 1e-5, "{case} {}: {fz} N", info.name);
            // The requirement: static shear below 2 % of the vertical load (the half-beam
            // layout had 46 %: a 0.6 m lever over the 1.3 m pin-to-spring height).
            assert!(fy.abs() <= 0.02 * fz.abs(), "{case} {}: shear {fy} N of {fz} N", info.name);
        }
        // The moment of the two air-spring loads about the pin vanishes (±0.6 m lever each).
        let [l, r] = [&model.air_springs()[0], &model.air_springs()[1]];
        let moment = model.component_force_n(l, &eq.state)[2] * v.bogie.geometry.air_spring_y_m
            - model.component_force_n(r, &eq.state)[2] * v.bogie.geometry.air_spring_y_m;
        assert!(moment.abs() < 1e-6 * hung_n, "{case}: {moment} N·m");
    }
}

#[test]
fn load_cases_add_the_passenger_weight_and_keep_the_levelled_height() {
    let mut travel = Vec::new();
    for case in LoadCase::ALL {
        let d = description(case);
        let mut model = VehicleModel::new(&d).expect("model");
        let eq = model.settle().expect("equilibrium");
        let expected = (19_400.0 + d.vehicle.payload.mass_kg(case)) * STANDARD_GRAVITY_M_PER_S2;
        assert!((eq.weight_n / expected - 1.0).abs() < 1e-12, "{case}: {} N", eq.weight_n);
        // Levelled: every air spring sits at its design height (bump-stop travel = the
        // spring's compression) to well under a millimetre in every load case.
        for (k, stop) in model.stops().iter().enumerate() {
            if stop.name.ends_with("bump_stop") {
                let t = model.stop_travel_m(k, &eq.state);
                assert!(t.abs() < 1e-4, "{case} {}: {t} m", stop.name);
                travel.push(t);
            }
        }
    }
    assert_eq!(travel.len(), 16);
}

#[test]
fn a_bump_stop_pushes_back_with_its_stiffness_beyond_its_gap() {
    let d = description(LoadCase::Aw0);
    let mut model = VehicleModel::new(&d).expect("model");
    let eq = model.settle().expect("equilibrium");
    let k = model.stops().iter().position(|s| s.name == "front.air_spring.left.bump_stop");
    let k = k.expect("the front left bump stop");
    let stop = model.stops()[k].clone();
    let gap = d.vehicle.front.stops.air_spring_bump_gap_m;
    assert_eq!(stop.gap_m, gap);
    // Lift the front bolster (at rest) 10 mm beyond the gap towards its beam.
    let bolster = model.system().multibody().body_id("front.bolster").expect("bolster");
    let mut y = eq.state.clone();
    let (p, q) = model.system().multibody().body_pose(&y, bolster);
    let lift = gap + 0.010;
    model.system_mut().multibody_mut().set_body_pose(
        &mut y,
        bolster,
        p + nalgebra::Vector3::new(0.0, 0.0, lift),
        q,
    );
    let travel = model.stop_travel_m(k, &y);
    assert!((travel - lift - model.stop_travel_m(k, &eq.state)).abs() < 1e-12);
    let mbs = model.system_mut().multibody_mut();
    let mut wrenches = vec![Wrench::ZERO; mbs.n_elements()];
    mbs.element_wrenches_into(0.0, &y, &mut wrenches).expect("wrenches");
    let force = wrenches[stop.element.index()].force_n;
    // Hand check: 2 MN/m × (travel − gap) ≈ 2e6 × 0.010 = 20 kN downwards on the bolster.
    let expected = -stop.stiffness_n_per_m * (travel - gap);
    assert!((force.z - expected).abs() < 1e-6 * expected.abs(), "{force:?} vs {expected}");
    assert!(force.x.abs() < 1e-9 && force.y.abs() < 1e-9);
    // The rebound stop of the same spring is open.
    let rebound = model
        .stops()
        .iter()
        .find(|s| s.name == "front.air_spring.left.rebound_stop")
        .expect("rebound stop");
    assert_eq!(wrenches[rebound.element.index()].force_n.norm(), 0.0);
}

#[test]
fn box_girder_walls_share_the_alignment_and_differ_by_the_gauge() {
    let mut d = description(LoadCase::Aw0);
    let gauge_scale = d.irregularity.wall_gauge_psd_scale;
    assert_eq!(d.irregularity.wall_coherence, PairCoherence::AlignmentAndGauge);
    let model = VehicleModel::new(&d).expect("model");
    let g = model.guideway();
    let (left, right) = (g.profile_m(Rail::LeftGuide), g.profile_m(Rail::RightGuide));
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let gauge: Vec<f64> = left.iter().zip(&right).map(|(l, r)| l - r).collect();
    let mean: Vec<f64> = left.iter().zip(&right).map(|(l, r)| 0.5 * (l + r)).collect();
    // With independent walls the same streams give the wall profiles as they are: the gauge
    // is the right wall's profile × √scale and the mean the left wall's.
    d.irregularity.wall_coherence = PairCoherence::Independent;
    let independent = VehicleModel::new(&d).expect("model");
    let gi = independent.guideway();
    let (l0, r0) = (gi.profile_m(Rail::LeftGuide), gi.profile_m(Rail::RightGuide));
    for k in 0..left.len() {
        let g_expected = r0[k] * gauge_scale.sqrt();
        assert!((gauge[k] - g_expected).abs() < 1e-15, "{k}");
        assert!((mean[k] - l0[k]).abs() < 1e-15, "{k}");
    }
    // Gauge r.m.s. = √0.1 = 0.316 × a wall's alignment r.m.s.
    let ratio = rms(&gauge) / rms(&r0);
    assert!((ratio - gauge_scale.sqrt()).abs() < 1e-12);
    println!("gauge r.m.s. {:.3} mm, independent gauge {:.3} mm", 1e3 * rms(&gauge), {
        let diff: Vec<f64> = l0.iter().zip(&r0).map(|(l, r)| l - r).collect();
        1e3 * rms(&diff)
    });
}

#[test]
fn side_wheels_stay_on_the_walls_within_their_rating_at_aw0_and_aw3() {
    for case in [LoadCase::Aw0, LoadCase::Aw3] {
        let out = run_case(&description(case)).expect("run");
        let summary = RunSummary::from_run(&out);
        assert_eq!(summary.load_case, case);
        for kind in [WheelKind::Guide, WheelKind::Stable] {
            let loss = summary.max_contact_loss(kind);
            let peak = summary.max_peak_radial_force_n(kind);
            println!("{case} {}: contact loss {:.2} %, peak {peak:.0} N", kind.name(), 1e2 * loss);
            // The requirement: off the wall at most 1 % of the time, within the 9 kN rating.
            assert!(loss <= 0.01, "{case} {}: {loss}", kind.name());
            for t in summary.tyres_of(kind) {
                assert!(t.load_ratio() <= 1.0, "{case} {}: {} N", t.name, t.peak_radial_force_n);
            }
        }
        for t in summary.tyres_of(WheelKind::Driving) {
            assert_eq!(t.contact_loss_fraction, 0.0, "{case} {}", t.name);
            assert!(t.load_ratio() < 1.0 && t.deflection_ratio() < 1.0, "{case} {}", t.name);
        }
        // At the design speed on the default guideway no stop is touched.
        assert_eq!(summary.stops_touched().count(), 0, "{case}");
    }
}

#[test]
fn run_summary_matches_the_record_it_summarises() {
    let mut d = description(LoadCase::Aw1);
    // Independent walls: the side wheels do leave the walls, so the fractions are non-trivial.
    d.irregularity.wall_coherence = PairCoherence::Independent;
    d.run.duration_s = 6.0;
    let out = run_case(&d).expect("run");
    let s = RunSummary::from_run(&out);
    assert_eq!(s.load_case, LoadCase::Aw1);
    assert_eq!((s.tyres.len(), s.air_springs.len(), s.stops.len()), (24, 4, 12));
    let n = out.time_s.len() as f64;
    for (t, series) in s.tyres.iter().zip(&out.tyres) {
        let off = series.deflection_m.iter().filter(|d| **d <= 0.0).count() as f64;
        assert_eq!(t.contact_loss_fraction, off / n);
        let peak = series.radial_force_n.iter().copied().fold(f64::MIN, f64::max);
        assert_eq!(t.peak_radial_force_n, peak);
        assert!(t.rms_radial_force_n > 0.0 && t.rms_radial_force_n <= peak);
        // σ² = rms² − mean² (the summary computes σ in two passes about the mean; the
        // one-pass identity loses about rms²·1e-16·n to cancellation, far below 1e-9·rms²).
        let mean = series.radial_force_n.iter().sum::<f64>() / n;
        let var = t.rms_radial_force_n.powi(2) - mean * mean;
        assert!(
            (t.std_radial_force_n.powi(2) - var).abs() <= 1e-9 * t.rms_radial_force_n.powi(2),
            "{}: σ {} against rms {} and mean {mean}",
            t.name,
            t.std_radial_force_n,
            t.rms_radial_force_n
        );
    }
    assert!(s.max_contact_loss(WheelKind::Guide) > 0.0);
    // The side wheel that leaves its wall most often has a fluctuation beyond its preload.
    let worst = s
        .tyres_of(WheelKind::Guide)
        .chain(s.tyres_of(WheelKind::Stable))
        .max_by(|a, b| a.contact_loss_fraction.total_cmp(&b.contact_loss_fraction))
        .unwrap();
    assert!(worst.unloading_ratio() > 1.0, "{}: {}", worst.name, worst.unloading_ratio());
    for (a, series) in s.air_springs.iter().zip(&out.air_springs) {
        assert_eq!(a.static_lateral_shear_n, series.static_force_n[1]);
        assert!(a.stroke_min_m < 0.0 && a.stroke_max_m > 0.0, "{}", a.name);
    }
    // A stop with a gap below the travel reached is reported touched: shrink one gap.
    let mut d = d.clone();
    d.vehicle.front.stops.air_spring_bump_gap_m = 1e-4;
    let out = run_case(&d).expect("run");
    let s = RunSummary::from_run(&out);
    let touched: Vec<&str> = s.stops_touched().map(|t| t.name.as_str()).collect();
    assert!(touched.iter().any(|n| n.starts_with("front.air_spring.")), "{touched:?}");
    assert!(touched.iter().all(|n| n.starts_with("front.air_spring.")), "{touched:?}");
    for t in s.stops_touched() {
        assert!(t.contact_fraction > 0.0 && t.peak_force_n > 0.0);
    }
}
