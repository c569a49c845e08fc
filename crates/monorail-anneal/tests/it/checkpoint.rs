//! Checkpoint at a level (or mid-level, or during the temperature probe), serialise to JSON,
//! resume: the final result is bit-identical to the uninterrupted run.

use std::ops::ControlFlow;

use monorail_anneal::{
    AnnealError, Bounds, FnProblem, MssaReport, MssaState, NoopObserver, Observer, Problem,
    StopReason, TestFunction, TestProblem, minimise, resume,
};

/// Keeps the JSON of the `wanted`-th checkpoint offered, optionally stopping the run there.
struct Grab {
    wanted: usize,
    seen: usize,
    json: Option<String>,
    stop: bool,
}

impl<E> Observer<E> for Grab {
    fn on_checkpoint(&mut self, state: &MssaState) -> ControlFlow<()> {
        self.seen += 1;
        if self.seen == self.wanted {
            self.json = Some(serde_json::to_string(state).expect("state serialises"));
            if self.stop {
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }
}

fn problem() -> TestProblem {
    TestProblem::new(TestFunction::Rastrigin, 3).expect("standard box")
}

fn config() -> monorail_anneal::MssaConfig {
    let mut config = crate::short_config(3, 21);
    config.checkpoint_every_batches = Some(7);
    config
}

fn resumed_from(wanted: usize, stop: bool) -> (MssaReport, MssaState) {
    let mut grab = Grab { wanted, seen: 0, json: None, stop };
    let first = minimise(&problem(), &config(), &mut grab).expect("run");
    if stop {
        assert_eq!(first.stop_reason, StopReason::Observer);
    }
    let json = grab.json.expect("checkpoint offered");
    let state: MssaState = serde_json::from_str(&json).expect("state deserialises");
    let report = resume(&problem(), state.clone(), &mut NoopObserver).expect("resume");
    (report, state)
}

#[test]
fn resuming_any_checkpoint_reproduces_the_uninterrupted_run() {
    let full = format!("{:?}", minimise(&problem(), &config(), &mut NoopObserver).expect("run"));
    // Checkpoint 1 is taken during the T_i probe (batch 7 of 1 + 20), later ones at level
    // ends and every 7 batches within levels.
    let mut kinds = (false, false, false);
    for wanted in [1, 2, 5, 9, 16, 30] {
        for stop in [false, true] {
            let (report, state) = resumed_from(wanted, stop);
            assert_eq!(format!("{report:?}"), full, "checkpoint {wanted} (stop: {stop})");
            kinds.0 |= state.temperature() == 0.0;
            kinds.1 |= state.trial_idx() == 0 && state.temperature() > 0.0;
            kinds.2 |= state.trial_idx() > 0;
        }
    }
    assert_eq!(kinds, (true, true, true), "probe, level-end and mid-level checkpoints covered");
}

#[test]
fn a_checkpoint_refuses_another_problem() {
    let mut grab = Grab { wanted: 3, seen: 0, json: None, stop: true };
    minimise(&problem(), &config(), &mut grab).expect("run");
    let state: MssaState = serde_json::from_str(&grab.json.expect("taken")).expect("parse");
    let other = FnProblem::new(Bounds::cube(3, -1.0, 1.0).expect("box"), |x: &[f64]| {
        Ok::<f64, String>(x[0])
    });
    let err = resume(&other, state, &mut NoopObserver).expect_err("bounds differ");
    assert_eq!(err, AnnealError::CheckpointBoundsMismatch { checkpoint_dim: 3, problem_dim: 3 });
}

/// Keeps every checkpoint offered, as JSON.
struct KeepAll(Vec<String>);

impl<E> Observer<E> for KeepAll {
    fn on_checkpoint(&mut self, state: &MssaState) -> ControlFlow<()> {
        self.0.push(serde_json::to_string(state).expect("state serialises"));
        ControlFlow::Continue(())
    }
}

#[test]
fn every_offered_checkpoint_validates_and_edited_fields_are_named() {
    let mut config = config();
    config.checkpoint_every_batches = Some(1);
    let mut all = KeepAll(Vec::new());
    minimise(&problem(), &config, &mut all).expect("run");
    assert!(all.0.len() > 50, "{} checkpoints", all.0.len());
    // No false alarm: every state the optimiser itself offers (probe, mid-level, level end)
    // passes the field checks.
    let bounds = problem().bounds().clone();
    for (idx, json) in all.0.iter().enumerate() {
        let state: MssaState = serde_json::from_str(json).expect("deserialises");
        state.validate(&bounds).unwrap_or_else(|err| panic!("checkpoint {idx}: {err}"));
    }
    let base: serde_json::Value = serde_json::from_str(&all.0[all.0.len() / 2]).expect("json");
    type Edit = fn(&mut serde_json::Value);
    let edits: [(&str, Edit); 6] = [
        ("level_idx", |s| s["level_idx"] = 999.into()),
        ("chains.current_x", |s| s["chains"][0]["current_x"][0] = 1e300.into()),
        ("chains.rng", |s| s["chains"][1]["rng"] = serde_json::json!({ "s": [0, 0, 0, 0] })),
        ("trial_idx", |s| s["trial_idx"] = 100_000.into()),
        ("best_chain", |s| s["best_chain"] = 77.into()),
        ("temperature", |s| s["temperature"] = (-3.0).into()),
    ];
    for (field, edit) in edits {
        let mut value = base.clone();
        edit(&mut value);
        let state: MssaState = serde_json::from_value(value).expect("still a state");
        let err = state.validate(&bounds).expect_err(field);
        assert_eq!(err, AnnealError::CorruptCheckpoint { field }, "{field}");
    }
}
