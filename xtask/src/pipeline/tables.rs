//! CSV tables of an optimise run: every evaluation, the Pareto set, and the optimiser's
//! history (MSSA: per level and chain, the data of the paper's Fig. 14; the efficient
//! optimiser: per iteration).

use std::fmt::Write as _;

use monorail_anneal::{IterationRecord, LevelRecord};
use monorail_study::driver::OptimiserReport;

use crate::pipeline::{
    evaluations::{EvaluationRecord, Stage},
    vehicle::CONSTRAINT_NAMES,
};

/// Quotes a CSV field when it holds a comma, quote or line break (RFC 4180).
pub(crate) fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// The optimiser step of each record: its temperature level (MSSA) or iteration (efficient);
/// None outside them (the Sobol step, MSSA's start and probe batches, no report).
fn steps_of(records: &[EvaluationRecord], report: Option<&OptimiserReport>) -> Vec<Option<u32>> {
    let n_anneal = records.iter().filter(|r| r.stage == Stage::Annealing).count();
    let steps = report.map_or_else(|| vec![None; n_anneal], |r| r.step_of_evaluations(n_anneal));
    let mut anneal_idx = 0;
    records
        .iter()
        .map(|r| {
            if r.stage != Stage::Annealing {
                return None;
            }
            anneal_idx += 1;
            steps[anneal_idx - 1]
        })
        .collect()
}

/// `evaluations.csv` (all records, `which` = None) or `pareto.csv` (the listed records):
/// `eval_idx,stage,level,ob,g1_sperling,g2_wear,g3_noise,g4_stress,status,<x of every
/// parameter>`; `level` is the MSSA temperature level or the efficient optimiser's iteration.
/// When the run has constraints, `margin_<constraint>` for each follows (relative margin
/// (limit − value)/limit; an infeasible point keeps its scores and margins, its status says
/// which constraint it breaks).
pub(crate) fn evaluations_csv(
    records: &[EvaluationRecord],
    report: Option<&OptimiserReport>,
    names: &[String],
    which: Option<&[usize]>,
) -> String {
    let levels = steps_of(records, report);
    let mut text =
        String::from("eval_idx,stage,level,ob,g1_sperling,g2_wear,g3_noise,g4_stress,status");
    for name in names {
        let _ = write!(text, ",x_{name}");
    }
    let with_margins = records.iter().any(|r| r.scores.is_some_and(|s| s.margins.is_some()));
    if with_margins {
        for name in CONSTRAINT_NAMES {
            let _ = write!(text, ",margin_{name}");
        }
    }
    text.push('\n');
    let all: Vec<usize>;
    let indices = match which {
        Some(idx) => idx,
        None => {
            all = (0..records.len()).collect();
            &all
        }
    };
    for &idx in indices {
        let r = &records[idx];
        let level = levels[idx].map_or(String::new(), |l| l.to_string());
        let _ = write!(text, "{idx},{},{level}", r.stage.name());
        match (&r.scores, &r.error) {
            (Some(s), error) => {
                let status = error
                    .as_deref()
                    .map_or_else(|| "ok".to_owned(), |e| csv_field(&format!("invalid: {e}")));
                let _ =
                    write!(text, ",{},{},{},{},{},{status}", s.ob, s.g[0], s.g[1], s.g[2], s.g[3]);
            }
            (None, error) => {
                let message = error.as_deref().unwrap_or("failed");
                let _ = write!(text, ",,,,,,{}", csv_field(&format!("invalid: {message}")));
            }
        }
        for x in &r.x {
            let _ = write!(text, ",{x}");
        }
        if with_margins {
            match r.scores.and_then(|s| s.margins) {
                Some(margins) => margins.iter().for_each(|m| {
                    let _ = write!(text, ",{m}");
                }),
                None => text.push_str(&",".repeat(CONSTRAINT_NAMES.len())),
            }
        }
        text.push('\n');
    }
    text
}

/// `history.csv` of either optimiser ([`mssa_history_csv`], [`efficient_history_csv`]).
pub(crate) fn history_csv(report: &OptimiserReport, selected_names: &[String]) -> String {
    match report {
        OptimiserReport::Mssa(r) => mssa_history_csv(&r.history, selected_names),
        OptimiserReport::Efficient(r) => efficient_history_csv(&r.history),
    }
}

/// `history.csv` of the efficient optimiser: one row per iteration — iteration, restart,
/// visiting temperature, current and best ob at its end, accepted proposals, local-search
/// evaluations, cumulative evaluations.
pub(crate) fn efficient_history_csv(history: &[IterationRecord]) -> String {
    let mut text = String::from(
        "iteration,restart,temperature,current_ob,best_ob,n_accepted,\
         n_local_search_evaluations,n_evaluations\n",
    );
    for it in history {
        let _ = writeln!(
            text,
            "{},{},{},{},{},{},{},{}",
            it.iteration_idx,
            it.restart_idx,
            it.temperature,
            it.current_value,
            it.best_value,
            it.n_accepted,
            it.n_local_search_evaluations,
            it.n_evaluations
        );
    }
    text
}

/// `history.csv` of MSSA: one row per temperature level and chain — level, temperature,
/// inverse temperature, step scale, chain, current and best ob, acceptance, counts, and the
/// chain's current x of every selected parameter (the "optimisation path" of Fig. 14b).
pub(crate) fn mssa_history_csv(history: &[LevelRecord], selected_names: &[String]) -> String {
    let mut text = String::from(
        "level,temperature,inverse_temperature,step_scale,chain,current_ob,best_ob,\
         acceptance_ratio,n_trials,n_accepted,n_invalid,n_evaluations",
    );
    for name in selected_names {
        let _ = write!(text, ",x_{name}");
    }
    text.push('\n');
    for level in history {
        for (chain_idx, chain) in level.chains.iter().enumerate() {
            let _ = write!(
                text,
                "{},{},{},{},{chain_idx},{},{},{},{},{},{},{}",
                level.level_idx,
                level.temperature,
                1.0 / level.temperature,
                level.step_scale,
                chain.current_value,
                chain.best_value,
                chain.acceptance_ratio,
                chain.n_trials,
                chain.n_accepted,
                chain.n_invalid,
                level.n_evaluations
            );
            for x in &chain.current_x {
                let _ = write!(text, ",{x}");
            }
            text.push('\n');
        }
    }
    text
}
