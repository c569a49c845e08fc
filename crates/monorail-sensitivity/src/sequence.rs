//! The Sobol' low-discrepancy sequence with Joe–Kuo direction numbers, skip and scrambling.
//!
//! Direction numbers come from the `sobol` crate's `new-joe-kuo-6.21201` tables (Joe & Kuo 2008,
//! 21 201 dimensions; the first dimension is the van der Corput sequence). The points are
//! generated here in Gray-code order, like Joe & Kuo's `sobol.cc` and `scipy.stats.qmc.Sobol`, so
//! any point can be reached directly (skip and parallel chunks cost nothing) and no point
//! allocates.
//!
//! With `resolution_bits` = b, point n of dimension d is `x/2^b` with the b-bit integer
//! `x = shift_d ⊕ L_d·(⊕_{j: bit j of gray(n) set} v_{d,j})`. Unscrambled (`L = I`, shift 0) and
//! b = 30 this is bit-for-bit `scipy.stats.qmc.Sobol(d, scramble=False)` (scipy's default `bits`),
//! which SALib's `sample.sobol` uses.
//!
//! Scrambling ([`Scrambling::LinearMatrixShift`]) is Matoušek's (1998) random linear matrix
//! scrambling plus a random digital shift, the scheme scipy calls "LMS+shift": each dimension's
//! generator matrix is multiplied on the left by a random lower-triangular binary matrix with unit
//! diagonal, then XORed with a random b-bit shift. It keeps the (t, s)-sequence property and makes
//! the points uniformly distributed in [0,1)^d. The random bits come from
//! `Xoshiro256PlusPlus::seed_from_u64(seed)`, so a seed gives the same points on every machine
//! (but not scipy's points, which use NumPy's generator). [`Scrambling::DigitalShift`] applies the
//! shift alone.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::error::SensitivityError;

/// Randomisation of the Sobol' points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Scrambling {
    /// The plain Joe–Kuo sequence; the first point is the origin.
    None,
    /// A random digital shift (XOR of each dimension with a seeded random b-bit integer).
    DigitalShift {
        /// Seed of the random bits.
        seed: u64,
    },
    /// Random linear matrix scrambling plus digital shift (scipy's default "LMS+shift").
    LinearMatrixShift {
        /// Seed of the random bits.
        seed: u64,
    },
}

/// Options of the Sobol' sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SobolConfig {
    /// Points dropped from the start of the sequence (SALib's `skip_values`). Owen (2020) advises
    /// against skipping; prefer scrambling. Powers of two keep the balance properties.
    pub skip: u64,
    /// Randomisation of the points.
    pub scrambling: Scrambling,
    /// Bits of each coordinate, 1..=53 (points are multiples of 2^-bits; at most 2^bits points).
    /// [`SobolConfig::SCIPY_BITS`] reproduces scipy and SALib.
    pub resolution_bits: u32,
}

impl SobolConfig {
    /// The resolution scipy's `qmc.Sobol` (and so SALib) uses by default.
    pub const SCIPY_BITS: u32 = 30;
}

/// A Sobol' point generator of fixed dimension; cheap to share between threads (`&self` only).
#[derive(Debug, Clone)]
pub struct SobolSequence {
    n_dims: usize,
    bits: u32,
    skip: u64,
    /// Right-aligned b-bit direction numbers, `directions[dim * bits + j]`.
    directions: Vec<u64>,
    /// Right-aligned b-bit digital shift per dimension (zero when not shifted).
    shift: Vec<u64>,
}

impl SobolSequence {
    /// Largest supported dimension (Joe & Kuo's `new-joe-kuo-6.21201`).
    pub const MAX_DIMS: usize = 21_201;

    /// Builds the generator for `n_dims` dimensions.
    pub fn new(n_dims: usize, config: &SobolConfig) -> Result<Self, SensitivityError> {
        if n_dims == 0 || n_dims > Self::MAX_DIMS {
            return Err(SensitivityError::TooManyDimensions {
                requested: n_dims,
                max: Self::MAX_DIMS,
            });
        }
        let bits = config.resolution_bits;
        if !(1..=53).contains(&bits) {
            return Err(SensitivityError::InvalidResolution { bits });
        }
        let n_bits = bits as usize;
        // The three tables are prefixes of the same Joe–Kuo file; load the smallest that fits.
        let params = if n_dims <= 100 {
            sobol::params::JoeKuoD6::minimal()
        } else if n_dims <= 1000 {
            sobol::params::JoeKuoD6::standard()
        } else {
            sobol::params::JoeKuoD6::extended()
        };
        // 64-bit directions truncated to b bits equal directions computed with b bits: the
        // recurrence v_i = v_{i-s} ⊕ (v_{i-s} >> s) ⊕ Σ a_k v_{i-k} commutes with `>> (64 - b)`.
        let full = sobol::Sobol::<u64>::init_direction_vals::<u32>(n_dims, 64, &params);
        let mut directions = Vec::with_capacity(n_dims * n_bits);
        for dim_dirs in &full {
            directions.extend(dim_dirs[..n_bits].iter().map(|v| v >> (64 - bits)));
        }
        let mut shift = vec![0; n_dims];
        let mask = low_mask(bits);
        match config.scrambling {
            Scrambling::None => {}
            Scrambling::DigitalShift { seed } => {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
                for s in &mut shift {
                    *s = rng.next_u64() & mask;
                }
            }
            Scrambling::LinearMatrixShift { seed } => {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
                let mut rows = vec![0u64; n_bits];
                for dim in 0..n_dims {
                    // Row k (k = 0 is the most significant output digit) depends on input digits
                    // 0..=k: diagonal bit at position b-1-k, random bits above it.
                    for (k, row) in rows.iter_mut().enumerate() {
                        let diag = 1u64 << (n_bits - 1 - k);
                        let above = mask & !((diag << 1) - 1);
                        *row = diag | (rng.next_u64() & above);
                    }
                    for v in &mut directions[dim * n_bits..(dim + 1) * n_bits] {
                        *v = apply_lower_triangular(&rows, *v);
                    }
                }
                for s in &mut shift {
                    *s = rng.next_u64() & mask;
                }
            }
        }
        Ok(Self { n_dims, bits, skip: config.skip, directions, shift })
    }

    /// Number of dimensions.
    pub fn n_dims(&self) -> usize {
        self.n_dims
    }

    /// Resolution in bits.
    pub fn resolution_bits(&self) -> u32 {
        self.bits
    }

    /// Checks that points `offset..offset + n_points` (after the skip) exist.
    pub fn check_range(&self, offset: u64, n_points: u64) -> Result<(), SensitivityError> {
        let exhausted = SensitivityError::SequenceExhausted {
            skip: self.skip.saturating_add(offset),
            n_points,
            bits: self.bits,
        };
        let end = self
            .skip
            .checked_add(offset)
            .and_then(|s| s.checked_add(n_points))
            .ok_or(exhausted.clone())?;
        if end > 1u64 << self.bits { Err(exhausted) } else { Ok(()) }
    }

    /// Writes points `offset..offset + n_points` (counted after the skip) row-major into `out`
    /// (`n_points × n_dims` values in [0,1)). Allocates nothing.
    ///
    /// # Panics
    /// If `out.len() != n_points * n_dims`, or the points lie beyond the 2^bits of the sequence
    /// (check with [`SobolSequence::check_range`]).
    pub fn fill_into(&self, offset: u64, n_points: usize, out: &mut [f64]) {
        assert_eq!(out.len(), n_points * self.n_dims, "output buffer has the wrong length");
        if n_points == 0 {
            return;
        }
        let n_bits = self.bits as usize;
        let scale = (-(self.bits as f64)).exp2();
        let first = self.skip + offset;
        let last = first + n_points as u64 - 1;
        assert!(last >> self.bits == 0, "sobol point {last} beyond 2^{} points", self.bits);
        let gray = first ^ (first >> 1);
        for dim in 0..self.n_dims {
            let dirs = &self.directions[dim * n_bits..(dim + 1) * n_bits];
            let mut x = self.shift[dim];
            for (j, v) in dirs.iter().enumerate() {
                if (gray >> j) & 1 == 1 {
                    x ^= v;
                }
            }
            out[dim] = x as f64 * scale;
            // Gray-code step: gray(n + 1) = gray(n) ⊕ 2^ctz(n + 1).
            let mut index = first;
            for point in 1..n_points {
                index += 1;
                x ^= dirs[index.trailing_zeros() as usize];
                out[point * self.n_dims + dim] = x as f64 * scale;
            }
        }
    }

    /// Points `offset..offset + n_points` (after the skip), row-major, in a new vector.
    pub fn points(&self, offset: u64, n_points: usize) -> Result<Vec<f64>, SensitivityError> {
        self.check_range(offset, n_points as u64)?;
        let mut out = vec![0.0; n_points * self.n_dims];
        self.fill_into(offset, n_points, &mut out);
        Ok(out)
    }
}

fn low_mask(bits: u32) -> u64 {
    if bits >= 64 { u64::MAX } else { (1u64 << bits) - 1 }
}

/// y = L·x over GF(2), with `rows[k]` the mask of row k (output bit b-1-k).
fn apply_lower_triangular(rows: &[u64], x: u64) -> u64 {
    let n_bits = rows.len();
    let mut y = 0;
    for (k, row) in rows.iter().enumerate() {
        y |= u64::from((row & x).count_ones() & 1) << (n_bits - 1 - k);
    }
    y
}
