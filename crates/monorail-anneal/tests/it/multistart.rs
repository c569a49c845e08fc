//! MSSA selection (Eqs. 70–72): the result is the best of its chains, and each chain is exactly
//! the single-chain SA run on the same stream — lockstep batching couples nothing.

use monorail_anneal::{
    FinalTemperature, MssaConfig, NoopObserver, Parallelism, TestFunction, TestProblem, minimise,
};

fn config(n_starts: usize, stream_offset: u64) -> MssaConfig {
    // Fixed T_i (the paper's), so that the schedule does not depend on the number of chains.
    let mut config = MssaConfig::paper(11);
    config.n_starts = n_starts;
    config.stream_offset = stream_offset;
    config.trials_per_level = 40;
    config.final_temperature = FinalTemperature::Fixed(0.1);
    config.parallelism = Parallelism::Sequential;
    config
}

#[test]
fn mssa_equals_the_best_of_independent_single_chains() {
    let problem = TestProblem::new(TestFunction::Rastrigin, 4).expect("standard box");
    let multi = minimise(&problem, &config(5, 0), &mut NoopObserver).expect("valid run");
    let chain_best = multi.chains.iter().map(|c| c.best_value).fold(f64::INFINITY, f64::min);
    assert_eq!(multi.best_value, chain_best, "Eq. (70): Ebe = min EB");
    assert_eq!(multi.best_x, multi.chains[multi.best_chain].best_x, "Eq. (72)");
    for chain in &multi.chains {
        assert!(multi.best_value <= chain.best_value);
    }
    let mut distinct = 0;
    for chain_idx in 0..5 {
        let single =
            minimise(&problem, &config(1, chain_idx as u64), &mut NoopObserver).expect("run");
        let chain = &multi.chains[chain_idx];
        assert_eq!(single.best_value, chain.best_value, "chain {chain_idx} best");
        assert_eq!(single.best_x, chain.best_x, "chain {chain_idx} best point");
        assert_eq!(single.chains[0].current_x, chain.current_x, "chain {chain_idx} path end");
        assert_eq!(single.history.len(), multi.history.len());
        for (s, m) in single.history.iter().zip(&multi.history) {
            assert_eq!(s.chains[0], m.chains[chain_idx], "chain {chain_idx} level {}", m.level_idx);
        }
        assert!(multi.best_value <= single.best_value, "MSSA ≤ each single chain");
        distinct += usize::from(single.best_value != multi.best_value);
    }
    // The chains really are different searches (else the test above proves little).
    assert!(distinct >= 1, "all five chains ended on the same value");
}
