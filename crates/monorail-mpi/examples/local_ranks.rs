//! A batch spread over four in-process ranks (threads standing in for MPI processes) gives the
//! single-process outputs bit for bit; a worker's model error comes back as that row's error.
//! Run with `cargo run -p monorail-mpi --example local_ranks`; under a real MPI job the same
//! code runs with `MpiTransport` (feature `mpi`) in place of `local_group`.

use std::time::Duration;

use monorail_batch::{BatchModel, Parallelism};
use monorail_mpi::{Distributed, RootSettings, local_group, run_root, serve, share_config};

/// A 1 kg mass on a spring of stiffness k (N/m) with damping c (N·s/m): outputs the natural
/// frequency f = √(k/m)/2π (Hz) and the damping ratio ζ = c/(2√(km)); k ≤ 0 fails.
struct Oscillator {
    mass_kg: f64,
}

impl BatchModel for Oscillator {
    type Error = String;

    fn n_outputs(&self) -> usize {
        2
    }

    fn evaluate(&self, input: &[f64], output: &mut [f64]) -> Result<(), String> {
        let (k, c) = (input[0], input[1]);
        if k <= 0.0 {
            return Err(format!("stiffness {k} N/m is not positive"));
        }
        output[0] = (k / self.mass_kg).sqrt() / std::f64::consts::TAU;
        output[1] = c / (2.0 * (k * self.mass_kg).sqrt());
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let inputs: Vec<f64> =
        (0..10).flat_map(|i| [f64::from(i) * 400.0 - 400.0, 2.0 + f64::from(i)]).collect();
    let mut ranks = local_group(4).into_iter();
    let root = ranks.next().ok_or("no rank 0")?;
    let workers: Vec<_> = ranks
        .map(|rank| {
            std::thread::spawn(move || {
                let executor = Parallelism::Sequential.executor().map_err(|e| e.to_string())?;
                // Every rank builds its model from rank 0's configuration: here, the mass.
                serve(&rank, &executor, |config| {
                    std::str::from_utf8(config)
                        .map_err(|e| e.to_string())?
                        .parse::<f64>()
                        .map(|mass_kg| Oscillator { mass_kg })
                        .map_err(|e| e.to_string())
                })
                .map_err(|e| e.to_string())
            })
        })
        .collect();
    share_config(&root, b"1.0")?;
    let settings = RootSettings { timeout: Duration::from_secs(30), ..RootSettings::default() };
    let (distributed, results) = run_root(&root, &settings, |dispatcher| {
        let model = Oscillator { mass_kg: 1.0 };
        let mut outputs = vec![0.0; 20];
        let results = Distributed::new(&model, dispatcher).evaluate_batch(
            &inputs,
            2,
            &mut outputs,
            Parallelism::Sequential,
        );
        (outputs, results)
    })?;
    for worker in workers {
        let served = worker.join().map_err(|_| "a worker panicked")??;
        println!("worker: {} rows in {} batch(es)", served.evaluations, served.batches);
    }
    let mut single = vec![0.0; 20];
    let single_results = Parallelism::Sequential.executor()?.evaluate(
        &Oscillator { mass_kg: 1.0 },
        &inputs,
        2,
        &mut single,
    );
    assert_eq!(results, single_results, "the same row results");
    assert!(
        distributed.iter().zip(&single).all(|(a, b)| a.to_bits() == b.to_bits()),
        "the same outputs, bit for bit"
    );
    for (row, result) in results.iter().enumerate() {
        match result {
            Ok(()) => println!(
                "row {row}: f = {:.3} Hz, zeta = {:.4}",
                distributed[2 * row],
                distributed[2 * row + 1]
            ),
            Err(err) => println!("row {row}: failed: {err}"),
        }
    }
    println!("4 ranks = 1 process, bit for bit");
    Ok(())
}
