//! Same seed → bit-identical results for 1 and 2 threads (local pools, never the global one).

use monorail_anneal::{
    GaConfig, MssaConfig, NoopObserver, Parallelism, TestFunction, TestProblem, minimise,
    minimise_ga,
};

fn pool(n_threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(n_threads).build().expect("thread pool")
}

#[test]
fn mssa_history_is_identical_on_one_and_two_threads() {
    let problem = TestProblem::new(TestFunction::Ackley, 6).expect("standard box");
    let mut config = MssaConfig::default_preset(6, 99);
    config.trials_per_level = 30;
    config.cooling_factor = 0.7;
    config.parallelism = Parallelism::CurrentPool;
    let run = |n_threads| {
        pool(n_threads).install(|| minimise(&problem, &config, &mut NoopObserver)).expect("run")
    };
    // `Debug` prints every f64 with round-trip precision: equal strings ⇔ equal bits.
    let one = format!("{:?}", run(1));
    let two = format!("{:?}", run(2));
    assert_eq!(one, two);
    let mut sequential = config.clone();
    sequential.parallelism = Parallelism::Sequential;
    let seq = minimise(&problem, &sequential, &mut NoopObserver).expect("run");
    assert_eq!(format!("{seq:?}"), one, "sequential evaluation gives the same run");
    let mut private = config.clone();
    private.parallelism = Parallelism::Threads(std::num::NonZeroUsize::new(2).expect("2 > 0"));
    let private = minimise(&problem, &private, &mut NoopObserver).expect("run");
    assert_eq!(format!("{private:?}"), one, "a private 2-thread pool gives the same run");
}

#[test]
fn ga_history_is_identical_on_one_and_two_threads() {
    let problem = TestProblem::new(TestFunction::Rastrigin, 5).expect("standard box");
    let mut config = GaConfig::standard(3);
    config.max_generations = Some(40);
    let run = |n_threads| {
        pool(n_threads).install(|| minimise_ga(&problem, &config, &mut NoopObserver)).expect("run")
    };
    assert_eq!(format!("{:?}", run(1)), format!("{:?}", run(2)));
}
