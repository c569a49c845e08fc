//! The whole method on two parameters with a tiny budget: the baseline, a given selection and
//! multi-start simulated annealing over the two correction exponents, on short runs of the
//! default vehicle. Run with `cargo run --release -p monorail-study --example two_parameters`.

use monorail_study::{
    config::{self, PresetName, SelectionMethod},
    driver::{self, DriverSettings, Outcome, ParameterSpec, Start},
    objective::{VehicleObjective, metrics_config},
};
use monorail_vehicle::{ParamId, VehicleDescription};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let names = ["front.air_spring.cz", "front.driving_wheel.kr"];
    let parameters: Vec<ParameterSpec> = names
        .iter()
        .map(|n| ParameterSpec { name: n.to_string(), x_min: -0.5, x_max: 0.5 })
        .collect();
    let ids: Vec<ParamId> = names.iter().map(|n| n.parse()).collect::<Result<_, _>>()?;

    let mut study = config::preset(PresetName::Quick);
    study.selection.method = SelectionMethod::Given;
    study.selection.parameters = names.iter().map(|n| n.to_string()).collect();
    // The default optimiser (the efficient one) on a tiny budget: 40 vehicle runs, two at a
    // time.
    study.annealing.batch_size = 2;
    study.annealing.max_evaluations = 40;

    let mut vehicle = VehicleDescription::safege_default();
    vehicle.run.duration_s = 7.0; // one 5 s Sperling window after the 2 s transient
    let model = VehicleObjective::new(
        vehicle,
        ids,
        vec![0],
        metrics_config(study.objective.sensor_aggregation),
        monorail_metrics::Objective::new(study.objective.weights)?,
    )?;
    let settings = DriverSettings {
        parameters: &parameters,
        selection: &study.selection,
        annealing: &study.annealing,
        seed: study.seed,
        stop_after_levels: None,
        progress: &(),
    };
    let mut records = vec![driver::baseline(&model, &settings)?];
    let (selection, sensitivity, sobol) = driver::select(&model, &settings)?;
    records.extend(sobol);
    let start = Start { selection, sensitivity, records, state: None };
    let Outcome::Finished(finished) = driver::anneal_stage(&model, &settings, start, None)? else {
        return Err("the run stopped early".into());
    };
    let best = &finished.records[finished.best_record];
    println!(
        "{} evaluations, best ob = {:.4}",
        finished.records.len(),
        finished.report.best_value()
    );
    for (name, x) in names.iter().zip(&best.x) {
        println!("  {name:<24} x = {x:+.3} (k = {:.3}·k0)", 10f64.powf(*x));
    }
    Ok(())
}
