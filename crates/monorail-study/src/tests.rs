//! Unit tests of the study layer: presets and validation, the Pareto set, the driver on an
//! analytic model (determinism across thread counts, every evaluation kept, failed evaluations
//! never best, stop and resume through an in-memory checkpoint bit-identical to an
//! uninterrupted run) and the vehicle objective's common random numbers.

use monorail_vehicle::ParameterCatalogue;

use crate::{
    config::{self, AlgorithmChoice, PresetName, SelectionMethod},
    driver::{
        self, CheckpointSink, DriverSettings, OptimiserState, Outcome, ParameterSpec, ScoredModel,
        Start,
    },
    evaluations::{EvaluationRecord, Scores, Stage, pareto_front},
};

#[test]
fn every_preset_is_valid_and_the_quick_one_is_the_fixture() {
    let catalogue = ParameterCatalogue::safege_default();
    for name in PresetName::ALL {
        let preset = config::preset(name);
        config::validate(&preset, &catalogue).expect("preset validates");
        assert_eq!(preset.preset, name);
    }
    let quick = config::preset(PresetName::Quick);
    // The default: all 17 tied variables, a six-scenario duty cycle (four straight runs, a
    // curve and a braking run), constraints on, the project's metric forms, a three-seed hold-out check.
    assert_eq!(quick.selection.method, SelectionMethod::Given);
    assert!(quick.objective.symmetric_bogies);
    assert_eq!(quick.selection.parameters.len(), 17);
    assert!(quick.selection.parameters.iter().all(|n| n.starts_with("both.")));
    assert_eq!(quick.objective.scenarios.len(), 6);
    assert_eq!(quick.objective.scenarios.iter().filter(|s| s.route.is_some()).count(), 2);
    assert_eq!(quick.objective.metrics, monorail_metrics::MetricForms::default());
    assert!(quick.constraints.enabled);
    assert_eq!(quick.objective.holdout_seeds.len(), 3);
    let vars = crate::objective::design_variables(&catalogue, true, &Default::default());
    let names: Vec<&str> = vars.iter().map(|(p, _)| p.name.as_str()).collect();
    assert_eq!(names, quick.selection.parameters.iter().map(String::as_str).collect::<Vec<_>>());
    // The paper's objective on the old quick schedule: the default before the duty cycle.
    let old = config::preset(PresetName::QuickPaper);
    assert_eq!(old.selection.method, SelectionMethod::Sobol);
    assert_eq!((old.selection.samples, old.selection.top_k), (64, 14));
    assert_eq!(old.selection.parameters, config::PAPER_SELECTION.map(String::from).to_vec());
    assert_eq!(old.annealing.planned_evaluations(), 3224);
    assert_eq!(old.objective, config::ObjectiveConfig::paper());
    assert!(!old.constraints.enabled);
    assert_eq!((old.simulation.duration_s, old.simulation.transient_s), (Some(12.0), Some(2.0)));
    // The default optimiser is the efficient one; quick_paper keeps the budget of the MSSA
    // schedule it replaced (4 × (1 + 5 + 20 × 40) = 3224).
    assert_eq!(quick.annealing.algorithm, AlgorithmChoice::Efficient);
    assert_eq!(old.annealing.algorithm, AlgorithmChoice::Efficient);
    let paper = config::preset(PresetName::Paper);
    assert_eq!(paper.annealing.algorithm, AlgorithmChoice::Mssa);
    assert_eq!(paper.objective, config::ObjectiveConfig::paper());
    assert!(!paper.constraints.enabled);
    // docs/method.md §6.8: T_i = 100, T_e = 0.01, C_l = 0.9, L_k = 100, n = 5.
    let mssa = paper.annealing.to_mssa(14, 0);
    assert_eq!(mssa.n_starts, 5);
    assert_eq!(mssa.cooling_factor, 0.9);
    assert_eq!(mssa.trials_per_level, 100);
    assert_eq!(mssa.initial_temperature, monorail_anneal::InitialTemperature::Fixed(100.0));
    assert_eq!(mssa.final_temperature, monorail_anneal::FinalTemperature::Fixed(0.01));
    // 88 levels (100·0.9^87 ≥ 0.01 > 100·0.9^88) × 100 trials × 5 chains + 5 starts.
    assert_eq!(paper.annealing.planned_evaluations(), 5 + 88 * 100 * 5);
    assert_eq!((paper.selection.samples, paper.selection.top_k), (128, 14));
}

#[test]
fn tied_variables_scale_both_bogies_and_names_are_checked() {
    use crate::objective::{DesignVariable, corrected_variables};
    let tied = DesignVariable::from_name("both.air_spring.cz").unwrap();
    let ids: Vec<String> = tied.ids.iter().map(|id| id.to_string()).collect();
    assert_eq!(ids, ["front.air_spring.cz", "rear.air_spring.cz"]);
    assert_eq!(DesignVariable::from_name("rear.air_spring.cz").unwrap().ids.len(), 1);
    assert!(DesignVariable::from_name("both.air_spring.cq").is_err());
    let base = monorail_vehicle::VehicleDescription::safege_default();
    let moved = corrected_variables(&base, &[tied], &[0.3], 5).unwrap();
    for id in ["front.air_spring.cz", "rear.air_spring.cz"] {
        let id: monorail_vehicle::ParamId = id.parse().unwrap();
        let ratio = id.value(&moved.vehicle) / id.value(&base.vehicle);
        assert!((ratio - 10f64.powf(0.3)).abs() < 1e-12, "{id}: {ratio}");
    }
    assert_eq!(moved.irregularity.seed, 5);
    // Names must match the tying.
    let catalogue = ParameterCatalogue::safege_default();
    let mut c = config::preset(PresetName::Quick);
    c.selection.parameters = vec!["front.air_spring.cz".into()];
    let err = config::validate(&c, &catalogue).unwrap_err().to_string();
    assert!(err.contains("both.air_spring.cz"), "{err}");
    let mut c = config::preset(PresetName::QuickPaper);
    c.selection.parameters = vec!["both.air_spring.cz".into()];
    let err = config::validate(&c, &catalogue).unwrap_err().to_string();
    assert!(err.contains("symmetric_bogies = false"), "{err}");
}

#[test]
fn duty_cycle_and_constraint_fields_are_validated_by_name() {
    let catalogue = ParameterCatalogue::safege_default();
    let check = |edit: &dyn Fn(&mut config::OptimiseConfig), field: &str| {
        let mut c = config::preset(PresetName::Quick);
        edit(&mut c);
        match config::validate(&c, &catalogue) {
            Err(crate::ConfigError::Field { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    };
    check(&|c| c.objective.scenarios[1].weight = 0.0, "objective.scenarios[1].weight");
    check(&|c| c.objective.scenarios[2].speed_kmh = Some(-3.0), "objective.scenarios[2].speed_kmh");
    check(
        &|c| c.objective.scenarios[3].name = c.objective.scenarios[0].name.clone(),
        "objective.scenarios[3].name",
    );
    check(&|c| c.objective.holdout_seeds = vec![7, 7], "objective.holdout_seeds");
    // Route scenarios: a shipped name or a readable scenario file, their own speed profile,
    // a duration that stays on the route.
    let on_route = |c: &mut config::OptimiseConfig, route: &str| {
        c.objective.scenarios[0].route = Some(route.to_owned());
        c.objective.scenarios[0].speed_kmh = None;
    };
    check(&|c| on_route(c, "no_such_scenario.toml"), "objective.scenarios[0].route");
    check(&|c| on_route(c, " "), "objective.scenarios[0].route");
    check(
        &|c| {
            // 200 km/h for 12 s runs past the S-curve's end.
            on_route(c, "s_curve");
            c.objective.scenarios[0].speed_kmh = Some(200.0);
            c.objective.scenarios[0].duration_s = Some(12.0);
        },
        "objective.scenarios[0].speed_kmh",
    );
    check(
        &|c| {
            on_route(c, "s_curve");
            c.objective.scenarios[0].duration_s = Some(300.0);
        },
        "objective.scenarios[0].duration_s",
    );
    check(
        &|c| c.objective.scenarios[0].duration_s = Some(f64::NAN),
        "objective.scenarios[0].duration_s",
    );
    let mut c = config::preset(PresetName::Quick);
    on_route(&mut c, "depot_curve");
    config::validate(&c, &catalogue).expect("a shipped route scenario is valid");
    check(
        &|c| {
            c.simulation.track_seeds = vec![4];
            c.objective.holdout_seeds = vec![4];
        },
        "objective.holdout_seeds",
    );
    check(&|c| c.objective.basquin_exponent = 0.2, "objective.basquin_exponent");
    check(
        &|c| c.constraints.max_side_wheel_contact_loss = 1.5,
        "constraints.max_side_wheel_contact_loss",
    );
    check(
        &|c| c.constraints.min_car_body_damping_ratio = 0.0,
        "constraints.min_car_body_damping_ratio",
    );
    check(
        &|c| c.constraints.max_side_wheel_unloading = f64::NAN,
        "constraints.max_side_wheel_unloading",
    );
    check(&|c| c.constraints.search_allowance = 0.5, "constraints.search_allowance");
    check(&|c| c.constraints.search_allowance = -0.1, "constraints.search_allowance");
    // A file sets any subset; scenarios replace the preset's list whole.
    let text = "[objective]\nholdout_seeds = []\n[[objective.scenarios]]\nname = \"slow\"\n\
                weight = 2.0\nspeed_kmh = 30.0\nload_case = \"aw2\"\n[constraints]\nenabled = false\n";
    let c = config::from_toml_str(text, std::path::Path::new("."), None).unwrap();
    assert_eq!(c.objective.scenarios.len(), 1);
    assert_eq!(c.objective.scenarios[0].load_case, Some(monorail_vehicle::LoadCase::Aw2));
    assert!(!c.constraints.enabled && c.objective.holdout_seeds.is_empty());
    assert!(c.objective.symmetric_bogies, "the rest comes from the preset");
    let bad = config::from_toml_str(
        "[[objective.scenarios]]\nname = \"a\"\nweight = 1.0\nspeed = 3.0\n",
        std::path::Path::new("."),
        None,
    );
    assert!(bad.is_err(), "unknown scenario field accepted");
}

#[test]
fn margins_round_trip_through_json_and_decide_feasibility() {
    let s = Scores::with_margins([1.0; 4], 1.0, [0.5, 0.0, f64::INFINITY, 0.1, 0.2, 0.3, 0.4, 0.5]);
    assert!(s.feasible());
    let text = serde_json::to_string(&s).unwrap();
    let back: Scores = serde_json::from_str(&text).unwrap();
    assert_eq!(back, s);
    let bad = Scores::with_margins([1.0; 4], 1.0, [0.5, -1e-9, 0.3, 0.1, 0.2, 0.3, 0.4, 0.5]);
    assert!(!bad.feasible());
    assert_eq!(bad.worst_margin(), Some((1, -1e-9)));
    let nan = Scores::with_margins([1.0; 4], 1.0, [0.5, f64::NAN, 0.3, 0.1, 0.2, 0.3, 0.4, 0.5]);
    assert!(!nan.feasible(), "an unevaluated constraint is not met");
    let nan_back: Scores = serde_json::from_str(&serde_json::to_string(&nan).unwrap()).unwrap();
    assert!(nan_back.margins.unwrap()[1].is_nan());
    // No constraints: no margins field, always feasible; old records without it still parse.
    let plain = Scores::new([1.0; 4], 1.0);
    assert!(plain.feasible() && !serde_json::to_string(&plain).unwrap().contains("margins"));
    let old: Scores = serde_json::from_str(r#"{"g":[1,1,1,1],"ob":1}"#).unwrap();
    assert_eq!(old, plain);
}

/// The quadratic model with a constraint x₀ ≥ 0.1 (margin x₀ − 0.1): its unconstrained
/// optimum (x₀ = 0.05 for g₁'s centre … ) lies outside it.
struct Constrained;

impl ScoredModel for Constrained {
    type Error = String;

    fn evaluate(&self, x: &[f64]) -> Result<Scores, String> {
        let s = Quadratic.evaluate(x)?;
        let mut margins = [1.0; crate::evaluations::N_CONSTRAINTS];
        margins[2] = x[0] - 0.1;
        Ok(Scores::with_margins(s.g, s.ob, margins))
    }

    fn constraint_names(&self) -> &[&'static str] {
        &crate::objective::CONSTRAINT_NAMES
    }
}

#[test]
fn infeasible_points_are_recorded_with_their_margins_and_never_best() {
    for algorithm in ALGORITHMS {
        let config = small_config(SelectionMethod::Given, algorithm);
        let params = parameters(6);
        let settings = DriverSettings {
            parameters: &params,
            selection: &config.selection,
            annealing: &config.annealing,
            seed: config.seed,
            stop_after_levels: None,
            progress: &(),
        };
        let mut records = vec![driver::baseline(&Constrained, &settings).unwrap()];
        // The baseline (x₀ = 0) breaks the constraint: recorded, flagged, never the answer.
        assert!(records[0].error.as_deref().unwrap().contains("wheel_peak_load margin"));
        let (selection, sensitivity, sobol) = driver::select(&Constrained, &settings).unwrap();
        records.extend(sobol);
        let start = Start { selection, sensitivity, records, state: None };
        let f = finished(driver::anneal_stage(&Constrained, &settings, start, None).unwrap());
        let infeasible: Vec<&EvaluationRecord> = f
            .records
            .iter()
            .filter(|r| r.stage == Stage::Annealing && r.scores.is_some_and(|s| !s.feasible()))
            .collect();
        assert!(!infeasible.is_empty(), "{algorithm:?}: the search never left the feasible set");
        for r in &infeasible {
            assert!(r.error.as_deref().unwrap().starts_with("outside the constraints"));
            assert!(r.scores.unwrap().margins.unwrap()[2] < 0.0);
        }
        let best = f.records[f.best_record].scores.unwrap();
        assert!(best.feasible() && f.records[f.best_record].x[0] >= 0.1, "{best:?}");
        // The best is the lowest ob among the feasible annealing records.
        let lowest = f
            .records
            .iter()
            .filter(|r| r.stage == Stage::Annealing)
            .filter_map(|r| r.scores.filter(Scores::feasible))
            .map(|s| s.ob)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(best.ob, lowest);
        assert!(pareto_front(&f.records).iter().all(|&i| f.records[i].scores.unwrap().feasible()));
    }
}

fn record_with(g: [f64; 4]) -> EvaluationRecord {
    EvaluationRecord {
        stage: Stage::Annealing,
        x: vec![0.0],
        scores: Some(Scores::new(g, g.iter().sum::<f64>() / 4.0)),
        error: None,
    }
}

#[test]
fn pareto_front_keeps_exactly_the_non_dominated_points() {
    let mut records = vec![
        record_with([1.0, 1.0, 1.0, 1.0]),  // 0: dominated by 1
        record_with([0.9, 1.0, 1.0, 1.0]),  // 1: front
        record_with([1.0, 0.5, 1.0, 1.2]),  // 2: front (best g2)
        record_with([0.9, 1.0, 1.0, 1.0]),  // 3: duplicate of 1, dropped
        record_with([2.0, 2.0, 0.1, 2.0]),  // 4: front (best g3)
        record_with([0.9, 1.0, 1.0, 0.99]), // 5: front, dominates 1 and 3
    ];
    records.push(EvaluationRecord {
        stage: Stage::Annealing,
        x: vec![0.0],
        scores: None,
        error: Some("diverged".into()),
    });
    assert_eq!(pareto_front(&records), vec![2, 4, 5]);
    // Brute force: a point is on the front iff no other valid point dominates it.
    let front = pareto_front(&records);
    for (i, r) in records.iter().enumerate() {
        let Some(s) = r.scores else { continue };
        let dominated = records.iter().filter_map(|o| o.scores).any(|o| {
            o.g.iter().zip(&s.g).all(|(a, b)| a <= b) && o.g.iter().zip(&s.g).any(|(a, b)| a < b)
        });
        let duplicate_of_earlier =
            records[..i].iter().any(|o| o.scores.is_some_and(|o| o.g == s.g));
        assert_eq!(front.contains(&i), !dominated && !duplicate_of_earlier, "record {i}");
    }
}

/// An analytic model with separable quadratic metrics, g(0) = 1, minimum inside the box, and a
/// "diverging" corner (x₀ > 0.35) that returns an error.
struct Quadratic;

impl Quadratic {
    const CENTRES: [[f64; 4]; 4] = [
        [0.3, -0.2, 0.1, 0.0],
        [0.1, 0.2, -0.3, 0.25],
        [-0.2, 0.0, 0.2, -0.1],
        [0.0, 0.1, 0.0, 0.3],
    ];
}

impl ScoredModel for Quadratic {
    type Error = String;

    fn evaluate(&self, x: &[f64]) -> Result<Scores, String> {
        if x[0] > 0.35 {
            return Err(format!("diverged at x0 = {}", x[0]));
        }
        let mut g = [0.0; 4];
        for (i, g_i) in g.iter_mut().enumerate() {
            let centre = Self::CENTRES[i];
            let at = |x: &[f64]| -> f64 {
                1.0 + x.iter().enumerate().map(|(j, v)| (v - centre[j % 4]).powi(2)).sum::<f64>()
            };
            *g_i = at(x) / at(&vec![0.0; x.len()]);
        }
        Ok(Scores::new(g, g.iter().sum::<f64>() * 0.25))
    }
}

fn parameters(n: usize) -> Vec<ParameterSpec> {
    (0..n).map(|i| ParameterSpec { name: format!("p{i}"), x_min: -0.5, x_max: 0.5 }).collect()
}

fn small_config(method: SelectionMethod, algorithm: AlgorithmChoice) -> config::OptimiseConfig {
    let mut c = config::preset(PresetName::Quick);
    c.annealing.algorithm = algorithm;
    c.annealing.batch_size = 4;
    c.selection.method = method;
    c.selection.parameters = vec!["p0".into(), "p2".into(), "p3".into()];
    c.selection.samples = 16;
    c.selection.top_k = 3;
    c.selection.resamples = 20;
    c.annealing.n_starts = 3;
    c.annealing.probe_trials = 3;
    c.annealing.trials_per_level = 8;
    c.annealing.cooling_factor = 0.6;
    c.annealing.max_evaluations = 400;
    c
}

/// A saved checkpoint: the records and the optimiser state.
type Saved = (Vec<EvaluationRecord>, OptimiserState);

/// Checkpoints kept in memory: the last records and optimiser state saved.
#[derive(Default)]
struct MemorySink {
    saved: Option<Saved>,
}

impl CheckpointSink for MemorySink {
    fn save(&mut self, records: &[EvaluationRecord], state: &OptimiserState) -> Result<(), String> {
        self.saved = Some((records.to_vec(), state.clone()));
        Ok(())
    }
}

/// Runs the driver in a private pool of `threads` threads, as `optimise --threads` does; with
/// `resume_from`, continues from that checkpoint (and the selection it was taken after).
fn run_driver(
    config: &config::OptimiseConfig,
    threads: usize,
    sink: Option<&mut MemorySink>,
    stop_after_levels: Option<u32>,
    resume_from: Option<(Vec<usize>, Saved)>,
) -> Outcome {
    let params = parameters(6);
    let settings = DriverSettings {
        parameters: &params,
        selection: &config.selection,
        annealing: &config.annealing,
        seed: config.seed,
        stop_after_levels,
        progress: &(),
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let start = match resume_from {
            Some((selection, (records, state))) => {
                Start { selection, sensitivity: None, records, state: Some(state) }
            }
            None => {
                let mut records = vec![driver::baseline(&Quadratic, &settings).unwrap()];
                let (selection, sensitivity, sobol) =
                    driver::select(&Quadratic, &settings).unwrap();
                records.extend(sobol);
                Start { selection, sensitivity, records, state: None }
            }
        };
        driver::anneal_stage(
            &Quadratic,
            &settings,
            start,
            sink.map(|s| s as &mut dyn CheckpointSink),
        )
        .unwrap()
    })
}

fn finished(outcome: Outcome) -> driver::Finished {
    match outcome {
        Outcome::Finished(f) => *f,
        Outcome::Stopped { levels } => panic!("stopped after {levels} levels"),
    }
}

const ALGORITHMS: [AlgorithmChoice; 2] = [AlgorithmChoice::Efficient, AlgorithmChoice::Mssa];

#[test]
fn driver_is_identical_on_one_and_two_threads_and_keeps_every_evaluation() {
    for algorithm in ALGORITHMS {
        for method in [SelectionMethod::Given, SelectionMethod::Sobol] {
            let config = small_config(method, algorithm);
            let one = finished(run_driver(&config, 1, None, None, None));
            let two = finished(run_driver(&config, 2, None, None, None));
            let case = format!("{algorithm:?} {method:?}");
            assert_eq!(one.records, two.records, "{case}");
            assert_eq!(one.report, two.report, "{case}");
            assert_eq!(one.report.algorithm(), algorithm);
            assert_eq!(one.selection, two.selection);
            // The baseline comes first and scores exactly ob = 1 (Eqs. 33–37: g(0) = 1).
            assert_eq!(one.records[0].stage, Stage::Baseline);
            assert_eq!(one.records[0].scores.unwrap().ob, 1.0);
            let n_anneal =
                one.records.iter().filter(|r| r.stage == Stage::Annealing).count() as u64;
            assert_eq!(n_anneal, one.report.stats().n_evaluations, "{case}: every one kept");
            assert!(n_anneal <= 400, "{case}: the budget of 400 was exceeded ({n_anneal})");
            let best = &one.records[one.best_record];
            assert_eq!(best.scores.unwrap().ob, one.report.best_value());
            assert!(best.error.is_none());
            // The failing corner was visited, counted, and never became the best.
            let n_failed = one.records.iter().filter(|r| r.error.is_some()).count();
            assert!(n_failed > 0, "{case}: the diverging corner was never sampled");
            assert!(one.report.best_value() < 1.0, "{case}: no improvement over the baseline");
            // Every optimiser evaluation belongs to a level or iteration, except MSSA's
            // start and probe batches (3 chains × (1 + 3 probes)).
            let steps = one.report.step_of_evaluations(n_anneal as usize);
            let n_outside = steps.iter().filter(|s| s.is_none()).count();
            match algorithm {
                AlgorithmChoice::Efficient => {
                    // The last iteration may be cut by the budget: at most one batch or one
                    // local search outside.
                    assert!(n_outside < 40, "{case}: {n_outside} evaluations in no iteration");
                }
                AlgorithmChoice::Mssa => assert_eq!(n_outside, 3 * (1 + 3), "{case}"),
            }
            if method == SelectionMethod::Sobol {
                let s = one.sensitivity.as_ref().unwrap();
                assert_eq!(s.n_runs, 16 * 8);
                assert_eq!(
                    one.records.iter().filter(|r| r.stage == Stage::Sensitivity).count(),
                    16 * 8
                );
            }
        }
    }
}

#[test]
fn stop_and_resume_gives_the_uninterrupted_result() {
    for algorithm in ALGORITHMS {
        let config = small_config(SelectionMethod::Sobol, algorithm);
        let reference = finished(run_driver(&config, 2, None, None, None));
        assert!(reference.report.n_steps() > 3, "{algorithm:?}: too few steps to interrupt");
        let mut sink = MemorySink::default();
        match run_driver(&config, 2, Some(&mut sink), Some(2), None) {
            Outcome::Stopped { levels } => assert_eq!(levels, 2),
            Outcome::Finished(_) => panic!("{algorithm:?}: the run did not stop"),
        }
        let saved = sink.saved.take().expect("a checkpoint was saved");
        match &saved.1 {
            OptimiserState::Mssa(state) => assert_eq!(state.level_idx(), 2),
            OptimiserState::Efficient(state) => assert_eq!(state.iteration_idx(), 2),
        }
        assert_eq!(saved.1.algorithm(), algorithm);
        // The state survives its JSON form (what a checkpoint file holds) exactly.
        let text = serde_json::to_string(&saved.1).unwrap();
        let back: OptimiserState = serde_json::from_str(&text).unwrap();
        assert_eq!(back, saved.1);
        // Resume on a different thread count: still identical.
        let resumed = finished(run_driver(
            &config,
            1,
            None,
            None,
            Some((reference.selection.clone(), (saved.0, back))),
        ));
        assert_eq!(resumed.records, reference.records, "{algorithm:?}");
        assert_eq!(resumed.report, reference.report, "{algorithm:?}");
        assert_eq!(resumed.best_record, reference.best_record);
    }
}

#[test]
fn a_checkpoint_of_the_other_algorithm_is_refused() {
    let config = small_config(SelectionMethod::Given, AlgorithmChoice::Mssa);
    let mut sink = MemorySink::default();
    let _ = run_driver(&config, 1, Some(&mut sink), Some(1), None);
    let (records, state) = sink.saved.take().expect("a checkpoint was saved");
    let efficient = small_config(SelectionMethod::Given, AlgorithmChoice::Efficient);
    let params = parameters(6);
    let settings = DriverSettings {
        parameters: &params,
        selection: &efficient.selection,
        annealing: &efficient.annealing,
        seed: efficient.seed,
        stop_after_levels: None,
        progress: &(),
    };
    let start = Start { selection: vec![0, 2, 3], sensitivity: None, records, state: Some(state) };
    let err = driver::anneal_stage(&Quadratic, &settings, start, None).unwrap_err();
    assert!(err.to_string().contains("`mssa` run"), "{err}");
}

/// The default vehicle with short runs (7 s, 5 s recorded: one Sperling window).
fn short_vehicle() -> monorail_vehicle::VehicleDescription {
    let mut d = monorail_vehicle::VehicleDescription::safege_default();
    d.run.duration_s = 7.0;
    d.run.transient_s = 2.0;
    d
}

#[test]
fn vehicle_objective_uses_common_random_numbers_and_averages_track_seeds() {
    use crate::objective::{VehicleObjective, metrics_config};
    use monorail_vehicle::ParamId;
    let ids: Vec<ParamId> = ["front.air_spring.cz", "rear.driving_wheel.kr"]
        .iter()
        .map(|n| n.parse().unwrap())
        .collect();
    let metrics = metrics_config(config::SensorChoice::Maximum);
    let weights = monorail_metrics::Objective::new([0.4, 0.3, 0.1, 0.2]).unwrap();
    let build = |seeds: Vec<u64>| {
        VehicleObjective::new(short_vehicle(), ids.clone(), seeds, metrics, weights).unwrap()
    };
    let both = build(vec![1, 2]);
    let x = [0.2, -0.3];
    let scores = both.evaluate(&x).unwrap();
    // Common random numbers: the same point scores bit-identically every time, and the
    // baseline scores exactly g = 1 (Eqs. 33–36).
    assert_eq!(both.evaluate(&x).unwrap(), scores);
    assert_eq!(both.evaluate(&[0.0, 0.0]).unwrap().g, [1.0; 4]);
    // Several seeds: gᵢ is the mean of the per-seed ratios, ob = Σwᵢgᵢ of those means.
    let one = build(vec![1]).evaluate(&x).unwrap();
    let two = build(vec![2]).evaluate(&x).unwrap();
    assert_ne!(one.g, two.g, "two track seeds gave the same metrics");
    for i in 0..4 {
        assert_eq!(scores.g[i], (one.g[i] + two.g[i]) / 2.0, "g{}", i + 1);
    }
    let weighted: f64 = [0.4, 0.3, 0.1, 0.2].iter().zip(&scores.g).map(|(w, g)| w * g).sum();
    assert_eq!(scores.ob, weighted);
}

#[test]
fn the_duty_cycle_normalises_each_scenario_and_records_every_margin() {
    use crate::objective::{
        CONSTRAINT_NAMES, ConstraintSettings, DesignVariable, Scenario, VehicleObjective,
        metrics_config,
    };
    use monorail_vehicle::LoadCase;
    let variables: Vec<DesignVariable> = ["both.air_spring.cz", "both.driving_wheel.kr"]
        .iter()
        .map(|n| DesignVariable::from_name(n).unwrap())
        .collect();
    let scenarios = vec![
        Scenario::straight("a", 3.0, Some(60.0), Some(LoadCase::Aw0)),
        Scenario::straight("b", 1.0, Some(40.0), Some(LoadCase::Aw3)),
    ];
    let metrics = metrics_config(config::SensorChoice::Maximum);
    let objective = monorail_metrics::Objective::equal_weights();
    // The default 10-s records: the side-wheel limits are statistics of the record, sized for
    // its length.
    let mut vehicle = short_vehicle();
    vehicle.run.duration_s = 12.0;
    let model = VehicleObjective::duty_cycle(
        vehicle,
        variables,
        scenarios,
        vec![1],
        metrics,
        objective,
        Some(ConstraintSettings::project_default()),
    )
    .unwrap();
    assert_eq!(model.scenarios()[0].weight, 0.75, "weights are normalised");
    // The baseline scores g = 1 in every scenario and satisfies every constraint.
    let base = model.evaluate(&[0.0, 0.0]).unwrap();
    assert_eq!(base.g, [1.0; 4]);
    let m = base.margins.expect("constraints on");
    assert!(
        base.feasible(),
        "the default vehicle breaks a constraint: {:?}",
        CONSTRAINT_NAMES.iter().zip(m).collect::<Vec<_>>()
    );
    // g of a design is the weighted mean of its scenarios' g, ob = Σwᵢgᵢ of it.
    let x = [0.2, -0.2];
    let (scores, per) = model.scenario_scores_at(&x).unwrap();
    assert_eq!(model.evaluate(&x).unwrap(), scores);
    for i in 0..4 {
        let mean = 0.75 * per[0].g[i] + 0.25 * per[1].g[i];
        assert!((scores.g[i] - mean).abs() < 1e-15, "g{}", i + 1);
    }
    let ob: f64 = scores.g.iter().map(|g| 0.25 * g).sum();
    assert_eq!(scores.ob, ob);
    // Softer running tyres sink deeper at AW3: the static margin shrinks. (Much softer ones,
    // x = −0.5, sink so far at AW3 that the swept volume exceeds the tread's trapped air: the
    // noise model refuses the run, and the point is invalid.)
    let soft = model.evaluate(&[0.0, -0.15]).unwrap().margins.unwrap();
    assert!(soft[0] < m[0], "{} vs {}", soft[0], m[0]);
    // Hold-out: the baseline on unseen seeds still scores 1, with its margins.
    let holdout = model.holdout(&[0.0, 0.0], &[11, 12]).unwrap();
    assert_eq!(holdout.scores.g, [1.0; 4]);
    assert_eq!(holdout.scenarios.len(), 2);
    assert!(holdout.scores.margins.is_some());
    // The search's margins are against the limits tightened by the allowance a; the hold-out
    // check's against the nominal ones. On the same draw (seed 1) they map exactly: an upper
    // limit L gives m_search = 1 − (1 − m)/(1 − a), the damping ratio's lower limit
    // m_search = (1 + m)/(1 + a) − 1.
    let a = ConstraintSettings::project_default().search_allowance;
    assert!(a > 0.0);
    let nominal = model.holdout(&[0.0, 0.0], &[1]).unwrap().scores.margins.unwrap();
    for (i, (search, nominal)) in m.iter().zip(nominal).enumerate() {
        if CONSTRAINT_NAMES[i] == "car_body_clearance" {
            // No route in this duty cycle: nothing to limit, under either limit.
            assert_eq!((*search, nominal), (f64::INFINITY, f64::INFINITY));
            continue;
        }
        let expected = if CONSTRAINT_NAMES[i] == "car_body_damping_ratio" {
            (1.0 + nominal) / (1.0 + a) - 1.0
        } else {
            1.0 - (1.0 - nominal) / (1.0 - a)
        };
        assert!(
            (search - expected).abs() <= 1e-12 * expected.abs().max(1.0),
            "{}: search margin {search}, nominal {nominal}",
            CONSTRAINT_NAMES[i]
        );
        // Tighter wherever the value is not zero (a wheel that never left its wall has
        // margin 1 under any limit).
        assert!(
            *search < nominal || (nominal == 1.0 && *search == 1.0),
            "{}: the search limit is not tighter",
            CONSTRAINT_NAMES[i]
        );
    }
}

#[test]
fn a_route_scenario_decides_the_clearance_and_leaves_the_side_wheels_to_straight_track() {
    use crate::objective::{ConstraintSettings, DesignVariable, Scenario, VehicleObjective};
    use monorail_vehicle::RunSummary;
    let variables = vec![DesignVariable::from_name("both.air_spring.ky").unwrap()];
    let mut curve = Scenario::straight("S-curve", 1.0, None, None);
    curve.route = Some("s_curve".into());
    // 8 s from station 20 m at 60 km/h: into the left-hand arc, where the body swings out.
    curve.duration_s = Some(8.0);
    let build = |scenarios: Vec<Scenario>| {
        VehicleObjective::duty_cycle(
            short_vehicle(),
            variables.clone(),
            scenarios,
            vec![1],
            crate::objective::metrics_config(config::SensorChoice::Maximum),
            monorail_metrics::Objective::equal_weights(),
            Some(ConstraintSettings::project_default()),
        )
        .unwrap()
    };
    let only_curve = build(vec![curve.clone()]);
    let nominal = only_curve.holdout(&[0.0], &[1]).unwrap().scores.margins.unwrap();
    // No straight scenario: the side-wheel limits have nothing to judge.
    assert_eq!(nominal[3], f64::INFINITY);
    assert_eq!(nominal[6], f64::INFINITY);
    // The clearance margin is the envelope's own: the smallest gap over the half-width.
    let output = only_curve.run_scenario(0, &[0.0], 1).unwrap();
    let curving = RunSummary::from_run(&output).curving.expect("a route run");
    let expected = curving.min_clearance_margin_m / curving.envelope_half_width_m;
    assert!((nominal[7] - expected).abs() < 1e-12, "{} vs {expected}", nominal[7]);
    assert!(nominal[7] > 0.0 && nominal[7] < 1.0, "{}", nominal[7]);
    // The body swings out in the arc: less clearance than at rest (car half-width 1.25 m of
    // the 2.0 m envelope leaves 0.375 of it).
    assert!(nominal[7] < 0.375 - 1e-3, "no swing: {}", nominal[7]);
    // A softer hanger shear path (air spring ky) does not change the swing's quasi-static
    // part, but the design changes the route run: the objective sees it.
    let soft = only_curve.evaluate(&[-0.3]).unwrap();
    assert_ne!(soft.g, [1.0; 4]);
    // With a straight scenario beside it the side wheels are judged, on the straight run only.
    let both = build(vec![Scenario::straight("straight", 1.0, None, None), curve]);
    let m = both.holdout(&[0.0], &[1]).unwrap().scores.margins.unwrap();
    assert!(m[3].is_finite() && m[6].is_finite());
    assert_eq!(m[7], nominal[7]);
    // A route without curves (braking on a gradient) is judged for the side wheels too.
    let mut braking = Scenario::straight("braking", 1.0, None, None);
    braking.route = Some("gradient_braking".into());
    braking.duration_s = Some(8.0);
    let m = build(vec![braking]).holdout(&[0.0], &[1]).unwrap().scores.margins.unwrap();
    assert!(m[3].is_finite() && m[6].is_finite() && m[7].is_finite(), "{m:?}");
}
