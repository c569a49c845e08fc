//! Shared by the benches: the calling thread's CPU time as a criterion measurement (Linux).
//!
//! On a shared, overloaded machine criterion's wall clock also counts the time other processes
//! hold the core; the thread's CPU time (first field of `/proc/thread-self/schedstat`, updated at
//! scheduler ticks and switches) does not, though cache contention still shows.

use criterion::{
    Throughput,
    measurement::{Measurement, ValueFormatter},
};

/// The calling thread's time on a CPU, in ns (first field of `/proc/thread-self/schedstat`).
pub(crate) struct ThreadCpuTime;

pub(crate) fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// Formats nanoseconds like criterion's wall clock.
struct NanosFormatter;

impl ValueFormatter for NanosFormatter {
    fn scale_values(&self, typical_value: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical_value < 1e3 {
            (1.0, "ns")
        } else if typical_value < 1e6 {
            (1e-3, "µs")
        } else if typical_value < 1e9 {
            (1e-6, "ms")
        } else {
            (1e-9, "s")
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }

    fn scale_throughputs(
        &self,
        _: f64,
        throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        let elements = match throughput {
            Throughput::Elements(n) => *n as f64,
            _ => 1.0,
        };
        values.iter_mut().for_each(|v| *v = elements * 1e9 / *v);
        "elem/s"
    }

    fn scale_for_machines(&self, _: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;

    fn start(&self) -> u64 {
        thread_cpu_ns().expect("invariant: checked readable before use")
    }

    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns().expect("invariant: checked readable before use").saturating_sub(start)
    }

    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }

    fn zero(&self) -> u64 {
        0
    }

    fn to_f64(&self, value: &u64) -> f64 {
        *value as f64
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        &NanosFormatter
    }
}
