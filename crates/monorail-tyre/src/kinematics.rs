//! Contact kinematics in the tyre frame and the slip quantities derived from them (Eqs. 10, 13).

/// The state of one tyre contact, in the tyre frame (radial, rolling, axial); plain SI scalars.
///
/// The caller (a vehicle model) projects the wheel-centre velocity onto the tyre frame of the
/// surface it presses on; see the crate documentation for the frame and sign conventions.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactKinematics {
    /// Radial deflection δ, m: how far the undeformed tyre would penetrate the surface.
    /// δ > 0 is compressed (in contact); δ ≤ 0 is out of contact.
    pub deflection_m: f64,
    /// Deflection rate dδ/dt, m/s: > 0 while the tyre is being compressed.
    pub deflection_rate_m_per_s: f64,
    /// Velocity of the wheel centre relative to the surface along the rolling direction, m/s.
    pub rolling_velocity_m_per_s: f64,
    /// Velocity of the contact point relative to the surface along the axial (spin-axis)
    /// direction, m/s (the sideslip velocity).
    pub axial_velocity_m_per_s: f64,
    /// Wheel spin ω about the +axial direction relative to the wheel carrier, rad/s. Pure rolling
    /// is ω·R_e = v_x with R_e = R − δ the effective rolling radius.
    pub spin_rad_per_s: f64,
}

/// The two slips of Fiala's model (dimensionless).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Slip {
    /// Longitudinal slip s_x = (ω·R_e − v_x)/max(|v_x|, v_min) (Chrono's κ; the paper's s_x of
    /// Eq. 9). > 0 when the wheel spins faster than it rolls (driving), < 0 braking.
    pub sx: f64,
    /// Sideslip s_y = tan α = v_y/max(|v_x|, v_min) (Eq. 13): > 0 when the contact point slides
    /// towards +axial.
    pub sy: f64,
}

impl Slip {
    /// Combined slip magnitude s = √(s_x² + s_y²) of Eq. (10).
    ///
    /// Plain `sqrt` rather than `f64::hypot` (several times slower): slips beyond 1e150, where
    /// the squares would overflow, do not occur (they are bounded by |v|/v_min).
    #[inline]
    pub fn magnitude(&self) -> f64 {
        (self.sx * self.sx + self.sy * self.sy).sqrt()
    }
}

/// Effective rolling radius R_e = R − δ, with δ clamped to [0, R] (Chrono's Fiala tyre), m.
#[inline]
pub(crate) fn effective_rolling_radius(radius_m: f64, deflection_m: f64) -> f64 {
    radius_m - deflection_m.clamp(0.0, radius_m)
}

/// Slip from kinematics with the low-speed guard v_min (> 0): divides by max(|v_x|, v_min).
#[inline]
pub(crate) fn slip_from_kinematics(
    kin: &ContactKinematics,
    rolling_radius_m: f64,
    low_speed_guard_m_per_s: f64,
) -> Slip {
    let reference_speed = kin.rolling_velocity_m_per_s.abs().max(low_speed_guard_m_per_s);
    let inv = 1.0 / reference_speed;
    Slip {
        sx: (kin.spin_rad_per_s * rolling_radius_m - kin.rolling_velocity_m_per_s) * inv,
        sy: kin.axial_velocity_m_per_s * inv,
    }
}
