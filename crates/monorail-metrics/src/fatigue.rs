//! Fatigue: rainflow cycle counting (ASTM E1049-85 (2017), §5.4.4) and the damage-equivalent
//! load of a Basquin S–N curve.
//!
//! # Rainflow counting (ASTM E1049-85 §5.4.4)
//! The record is first reduced to its reversals (turning points; the first and last samples are
//! kept, repeated values are merged). Then, with X the range of the newest two points on the
//! stack and Y the range of the two before them:
//! 1. read the next reversal onto the stack; with fewer than three points, read again;
//! 2. if X < Y, go to 1;
//! 3. if Y contains the starting point (the stack holds exactly three points), count Y as one
//!    half cycle, drop its first point and go to 2;
//! 4. otherwise count Y as one cycle, drop its two points and go to 2.
//!
//! At the end of the record every range left on the stack counts as a half cycle. This is the
//! standard's algorithm exactly, and its worked example (Fig. 6: −2, 1, −3, 5, −1, 3, −4, 4, −2
//! → ranges 3 ×½, 4 ×1½, 6 ×½, 8 ×1, 9 ×½) is a test; random records are compared cycle by cycle
//! with an independent implementation (`validation/rainflow/`).
//!
//! # Damage-equivalent load
//! With a Basquin S–N curve N(S) = K·S^(−m) (N cycles to failure at range S) and Miner's linear
//! damage rule, a record whose cycles have ranges Sᵢ and counts nᵢ (½ or 1) does the damage
//! D = Σ nᵢSᵢᵐ/K. The damage-equivalent range S_eq is the constant range that does the same
//! damage in N_eq cycles: S_eq = (Σ nᵢSᵢᵐ / N_eq)^(1/m). K cancels, so S_eq needs only m.
//! N_eq = f_eq·T for a record of duration T with the equivalent frequency f_eq (1 Hz by
//! default, the usual convention of load-spectrum reporting, e.g. IEC 61400-13). Two records of
//! the same duration compare by S_eq exactly as by their damage: D₁/D₀ = (S_eq,1/S_eq,0)ᵐ.

use crate::error::MetricsError;

/// One counted cycle of a rainflow count.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RainflowCycle {
    /// Range |x₁ − x₂|, in the record's unit.
    pub range: f64,
    /// Mean (x₁ + x₂)/2, in the record's unit.
    pub mean: f64,
    /// ½ (a half cycle) or 1 (a full cycle).
    pub count: f64,
    /// Index in the record of the cycle's first reversal.
    pub start_idx: usize,
    /// Index in the record of the cycle's second reversal.
    pub end_idx: usize,
}

/// Reusable state of a rainflow count: the reversal stack. Counting into an existing counter
/// allocates nothing once its stack has grown to the record's largest residue.
#[derive(Debug, Default, Clone)]
pub struct RainflowCounter {
    stack: Vec<(usize, f64)>,
}

impl RainflowCounter {
    /// A counter with an empty stack.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts the cycles of `samples` (ASTM E1049-85 §5.4.4, module docs), calling `on_cycle`
    /// for each in the order the standard counts them (full cycles as they close, then the
    /// residue's half cycles from the start). A record of fewer than two distinct values has no
    /// cycle. Non-finite samples give meaningless ranges: check the record first.
    pub fn count(&mut self, samples: &[f64], mut on_cycle: impl FnMut(RainflowCycle)) {
        let stack = &mut self.stack;
        stack.clear();
        // Reversals: the first sample, every strict turning point (plateaus merged), the last.
        if samples.len() < 2 {
            return;
        }
        RainflowStream::push_reversal(stack, (0, samples[0]), &mut on_cycle);
        let mut x = samples[1];
        let mut d_last = x - samples[0];
        let mut last_idx = 1;
        for (idx, &x_next) in samples.iter().enumerate().skip(2) {
            last_idx = idx;
            if x_next == x {
                continue;
            }
            let d_next = x_next - x;
            if d_last * d_next < 0.0 {
                RainflowStream::push_reversal(stack, (idx - 1, x), &mut on_cycle);
            }
            x = x_next;
            d_last = d_next;
        }
        RainflowStream::push_reversal(stack, (last_idx, samples[last_idx]), &mut on_cycle);
        // The residue: half cycles from the start.
        for pair in stack.windows(2) {
            on_cycle(cycle(pair[0], pair[1], 0.5));
        }
    }

    /// Every cycle of `samples`, in counting order (see [`RainflowCounter::count`]).
    pub fn cycles(&mut self, samples: &[f64]) -> Vec<RainflowCycle> {
        let mut out = Vec::new();
        self.count(samples, |c| out.push(c));
        out
    }

    /// Σ nᵢ·Sᵢᵐ over the cycles of `samples`: the Miner damage sum times K (module docs).
    pub fn damage_sum(&mut self, samples: &[f64], basquin_exponent: f64) -> f64 {
        let mut sum = 0.0;
        self.count(samples, |c| sum += c.count * c.range.powf(basquin_exponent));
        sum
    }
}

/// A rainflow count fed one sample at a time: the same cycles, in the same order and with the
/// same indices, as [`RainflowCounter::count`] of the whole record, but holding only the
/// residue (the reversal stack, which grows with the number of distinct range levels, not
/// with the record's length) and the last two points.
///
/// Full cycles are reported as they close; [`RainflowStream::finish`] adds the last sample as
/// a reversal and reports the residue's half cycles.
#[derive(Debug, Default, Clone)]
pub struct RainflowStream {
    stack: Vec<(usize, f64)>,
    /// Samples seen.
    n: usize,
    /// The first sample (until the second arrives).
    first: f64,
    /// The last distinct value and the difference that led to it.
    x: f64,
    d_last: f64,
    /// The last sample.
    last: f64,
}

impl RainflowStream {
    /// An empty count.
    pub fn new() -> Self {
        Self::default()
    }

    /// Samples seen so far.
    pub fn samples(&self) -> usize {
        self.n
    }

    /// Reversals held on the residue stack.
    pub fn residue_len(&self) -> usize {
        self.stack.len()
    }

    /// Reads the next sample, reporting every cycle it closes.
    pub fn push(&mut self, sample: f64, on_cycle: &mut impl FnMut(RainflowCycle)) {
        let idx = self.n;
        self.n += 1;
        match idx {
            0 => self.first = sample,
            1 => {
                // The first sample is always a reversal (module docs).
                Self::push_reversal(&mut self.stack, (0, self.first), on_cycle);
                self.x = sample;
                self.d_last = sample - self.first;
            }
            _ => {
                if sample != self.x {
                    let d_next = sample - self.x;
                    if self.d_last * d_next < 0.0 {
                        Self::push_reversal(&mut self.stack, (idx - 1, self.x), on_cycle);
                    }
                    self.x = sample;
                    self.d_last = d_next;
                }
            }
        }
        self.last = sample;
    }

    /// Ends the record: the last sample is a reversal, and the residue counts as half cycles
    /// from its start. The count is then empty again.
    pub fn finish(&mut self, on_cycle: &mut impl FnMut(RainflowCycle)) {
        if self.n >= 2 {
            Self::push_reversal(&mut self.stack, (self.n - 1, self.last), on_cycle);
            for pair in self.stack.windows(2) {
                on_cycle(cycle(pair[0], pair[1], 0.5));
            }
        }
        self.stack.clear();
        self.n = 0;
    }

    /// ASTM E1049-85 §5.4.4 steps 2–4 after reading `point` (as [`RainflowCounter::count`]).
    fn push_reversal(
        stack: &mut Vec<(usize, f64)>,
        point: (usize, f64),
        on_cycle: &mut impl FnMut(RainflowCycle),
    ) {
        stack.push(point);
        while stack.len() >= 3 {
            let n = stack.len();
            let (x1, x2, x3) = (stack[n - 3].1, stack[n - 2].1, stack[n - 1].1);
            let x = (x3 - x2).abs();
            let y = (x2 - x1).abs();
            if x < y {
                break;
            }
            if n == 3 {
                on_cycle(cycle(stack[0], stack[1], 0.5));
                stack.remove(0);
            } else {
                on_cycle(cycle(stack[n - 3], stack[n - 2], 1.0));
                let last = stack[n - 1];
                stack.truncate(n - 3);
                stack.push(last);
            }
        }
    }
}

/// The cycle between reversals `a` and `b` with `count` ½ or 1.
fn cycle(a: (usize, f64), b: (usize, f64), count: f64) -> RainflowCycle {
    RainflowCycle {
        range: (a.1 - b.1).abs(),
        mean: 0.5 * (a.1 + b.1),
        count,
        start_idx: a.0,
        end_idx: b.0,
    }
}

/// The S–N curve and reference cycle rate of the damage-equivalent load. Validated at
/// construction (and when deserialised).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "FatigueParamsFields")]
pub struct FatigueParams {
    basquin_exponent: f64,
    equivalent_frequency_hz: f64,
}

/// The unvalidated fields of [`FatigueParams`], for deserialisation.
#[derive(serde::Deserialize)]
struct FatigueParamsFields {
    basquin_exponent: f64,
    equivalent_frequency_hz: f64,
}

impl TryFrom<FatigueParamsFields> for FatigueParams {
    type Error = MetricsError;

    fn try_from(fields: FatigueParamsFields) -> Result<Self, MetricsError> {
        Self::new(fields.basquin_exponent, fields.equivalent_frequency_hz)
    }
}

impl FatigueParams {
    /// Basquin exponent `basquin_exponent` (m of N = K·S^(−m), ≥ 1 and finite) and equivalent
    /// frequency `equivalent_frequency_hz` (f_eq, Hz, positive and finite).
    pub fn new(basquin_exponent: f64, equivalent_frequency_hz: f64) -> Result<Self, MetricsError> {
        if !(basquin_exponent.is_finite() && basquin_exponent >= 1.0) {
            return Err(MetricsError::InvalidParameter {
                field: "basquin_exponent",
                requirement: "at least 1 and finite",
                value: basquin_exponent,
            });
        }
        Ok(Self {
            basquin_exponent,
            equivalent_frequency_hz: crate::record::check_positive(
                "equivalent_frequency_hz",
                equivalent_frequency_hz,
            )?,
        })
    }

    /// The project's default: m = 5 at f_eq = 1 Hz. m = 5 is the slope of the EN 1993-1-9
    /// (Eurocode 3, fatigue) S–N curves between 5·10⁶ and 10⁸ cycles, where the many small
    /// ride-vibration cycles of a service life fall for the steel parts that carry a bushing's
    /// load; a component with a measured S–N curve should use its own m.
    pub fn project_default() -> Self {
        Self { basquin_exponent: 5.0, equivalent_frequency_hz: 1.0 }
    }

    /// Basquin exponent m.
    pub fn basquin_exponent(&self) -> f64 {
        self.basquin_exponent
    }

    /// Equivalent frequency f_eq, Hz.
    pub fn equivalent_frequency_hz(&self) -> f64 {
        self.equivalent_frequency_hz
    }

    /// The damage-equivalent range (Σ nᵢSᵢᵐ / N_eq)^(1/m) of a damage sum Σ nᵢSᵢᵐ collected
    /// over `duration_s` (N_eq = f_eq·T).
    pub fn equivalent_range(&self, damage_sum: f64, duration_s: f64) -> f64 {
        let n_eq = self.equivalent_frequency_hz * duration_s;
        (damage_sum / n_eq).powf(1.0 / self.basquin_exponent)
    }
}
