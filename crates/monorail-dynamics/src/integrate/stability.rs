//! Stable step sizes for the explicit integrators from the model's fastest eigenvalue.

use crate::{DynamicsError, integrate::invalid};

/// Radius of the largest half-disc `{|z| ≤ r, Re z ≤ 0}` inside the stability region of
/// classical RK4, `|1 + z + z²/2 + z³/6 + z⁴/24| ≤ 1`.
///
/// Along the imaginary axis (undamped oscillator) the limit is `2√2 ≈ 2.828`, along the
/// negative real axis `2.785`; the smallest radius over all directions of the left half-plane
/// is `2.6156`, in the direction of damping ratio ≈ 0.54 (scanned numerically; the unit test
/// `rk4_stability_radius_is_the_minimum_over_the_left_half_plane` re-checks it). This constant
/// rounds it down, so `|λ|·h ≤ RK4_STABILITY_RADIUS` is stable for every damping ratio.
pub const RK4_STABILITY_RADIUS: f64 = 2.615;

/// Largest RK4 step, s, that is stable for every eigenvalue `λ` with
/// `|λ| ≤ max_eigenvalue_rad_per_s` and `Re λ ≤ 0`, times `safety_factor`:
/// `h = safety_factor · RK4_STABILITY_RADIUS / max_eigenvalue_rad_per_s`.
///
/// For a lightly damped element (damping ratio ≤ 1) `|λ|` is its undamped natural frequency
/// `√(k/m)` (rad/s) with `m` the smaller of the two masses it joins (or the reduced mass), and
/// for rotation `√(k_θ/I)`; for an overdamped one use
/// [`oscillator_max_eigenvalue_rad_per_s`]. A `safety_factor` of 0.5–0.8 leaves margin for the
/// coupling between elements, which raises the highest frequency above the single-element
/// estimate. Stability is not accuracy: resolving a mode needs `ω·h` well below 1.
///
/// # Errors
/// [`DynamicsError::InvalidSetting`] if the eigenvalue bound is not positive and finite or the
/// safety factor is outside `(0, 1]`.
pub fn rk4_stable_step_s(
    max_eigenvalue_rad_per_s: f64,
    safety_factor: f64,
) -> Result<f64, DynamicsError> {
    if !(max_eigenvalue_rad_per_s.is_finite() && max_eigenvalue_rad_per_s > 0.0) {
        return Err(invalid(
            "max_eigenvalue_rad_per_s",
            max_eigenvalue_rad_per_s,
            "positive and finite",
        ));
    }
    if !(safety_factor > 0.0 && safety_factor <= 1.0) {
        return Err(invalid("safety_factor", safety_factor, "in (0, 1]"));
    }
    Ok(safety_factor * RK4_STABILITY_RADIUS / max_eigenvalue_rad_per_s)
}

/// Largest eigenvalue magnitude, rad/s, of a single spring–damper–mass
/// `m·ẍ + c·ẋ + k·x = 0` (or its rotational analogue with inertia and torsional constants).
///
/// Roots of `m s² + c s + k`: for damping ratio `ζ = c / (2√(km)) ≤ 1` both have modulus
/// `ω_n = √(k/m)`; for `ζ > 1` they are real and the larger is `ω_n (ζ + √(ζ² − 1))`, which tends
/// to `c/m` for a damper with little stiffness. With `k = 0` the result is `c/m`.
///
/// # Errors
/// [`DynamicsError::InvalidSetting`] if the mass is not positive and finite, a coefficient is
/// negative or non-finite, or both coefficients are zero.
pub fn oscillator_max_eigenvalue_rad_per_s(
    stiffness: f64,
    damping: f64,
    mass: f64,
) -> Result<f64, DynamicsError> {
    if !(mass.is_finite() && mass > 0.0) {
        return Err(invalid("mass", mass, "positive and finite"));
    }
    if !(stiffness.is_finite() && stiffness >= 0.0) {
        return Err(invalid("stiffness", stiffness, "non-negative and finite"));
    }
    if !(damping.is_finite() && damping >= 0.0) {
        return Err(invalid("damping", damping, "non-negative and finite"));
    }
    if stiffness == 0.0 && damping == 0.0 {
        return Err(invalid("stiffness", stiffness, "positive when damping is zero"));
    }
    if stiffness == 0.0 {
        return Ok(damping / mass);
    }
    let omega_n = (stiffness / mass).sqrt();
    let zeta = damping / (2.0 * (stiffness * mass).sqrt());
    if zeta <= 1.0 { Ok(omega_n) } else { Ok(omega_n * (zeta + (zeta * zeta - 1.0).sqrt())) }
}
