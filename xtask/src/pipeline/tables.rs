//! CSV tables of an optimise run: every evaluation, the Pareto set, and the per-level,
//! per-chain annealing history (the data of the paper's Fig. 14).

use std::fmt::Write as _;

use monorail_anneal::LevelRecord;

use crate::pipeline::evaluations::{EvaluationRecord, Stage};

/// Quotes a CSV field when it holds a comma, quote or line break (RFC 4180).
pub(crate) fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// The annealing level of each record (None outside the annealing levels: the Sobol step and
/// the start and probe batches). Level k covers the annealing evaluations
/// [end_k − trials_k·n, end_k), with end_k the cumulative count at its end.
fn levels_of(records: &[EvaluationRecord], history: &[LevelRecord]) -> Vec<Option<u32>> {
    let spans: Vec<(u64, u64, u32)> = history
        .iter()
        .map(|level| {
            let per_chain = level.chains.first().map_or(0, |c| u64::from(c.n_trials));
            let trials = per_chain * level.chains.len() as u64;
            (level.n_evaluations - trials, level.n_evaluations, level.level_idx)
        })
        .collect();
    let mut anneal_idx = 0u64;
    records
        .iter()
        .map(|r| {
            if r.stage != Stage::Annealing {
                return None;
            }
            let i = anneal_idx;
            anneal_idx += 1;
            spans.iter().find(|(start, end, _)| (*start..*end).contains(&i)).map(|s| s.2)
        })
        .collect()
}

/// `evaluations.csv` (all records, `which` = None) or `pareto.csv` (the listed records):
/// `eval_idx,stage,level,ob,g1_sperling,g2_wear,g3_noise,g4_stress,status,<x of every
/// parameter>`.
pub(crate) fn evaluations_csv(
    records: &[EvaluationRecord],
    history: &[LevelRecord],
    names: &[String],
    which: Option<&[usize]>,
) -> String {
    let levels = levels_of(records, history);
    let mut text =
        String::from("eval_idx,stage,level,ob,g1_sperling,g2_wear,g3_noise,g4_stress,status");
    for name in names {
        let _ = write!(text, ",x_{name}");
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
            (Some(s), _) => {
                let _ = write!(text, ",{},{},{},{},{},ok", s.ob, s.g[0], s.g[1], s.g[2], s.g[3]);
            }
            (None, error) => {
                let message = error.as_deref().unwrap_or("failed");
                let _ = write!(text, ",,,,,,{}", csv_field(&format!("invalid: {message}")));
            }
        }
        for x in &r.x {
            let _ = write!(text, ",{x}");
        }
        text.push('\n');
    }
    text
}

/// `history.csv`: one row per temperature level and chain — level, temperature, inverse
/// temperature, step scale, chain, current and best ob, acceptance, counts, and the chain's
/// current x of every selected parameter (the "optimisation path" of Fig. 14b).
pub(crate) fn history_csv(history: &[LevelRecord], selected_names: &[String]) -> String {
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
