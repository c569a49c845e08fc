//! [`Tyre`]: a validated tyre and its hot force evaluation; [`ContactForces`], its output.

use crate::{
    error::TyreError,
    fiala,
    kinematics::{self, ContactKinematics, Slip},
    params::{CombinedSlip, CorneringStiffnessLaw, TyreParams},
    patch,
};

/// Forces and moments that the surface exerts on the wheel, in the tyre frame, plus the slips.
///
/// Signs (see the crate documentation): `radial_force_n` ≥ 0 pushes the wheel away from the
/// surface (along +radial); `rolling_force_n` acts along +rolling and has the sign of s_x;
/// `axial_force_n` acts along +axial and has the sign opposite to s_y. Both tangential forces
/// thus oppose the sliding velocity of the contact point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForces {
    /// Radial (normal) force F_r of Eq. (8), N, ≥ 0.
    pub radial_force_n: f64,
    /// Rolling-direction (longitudinal) force F_x of Eq. (9), N.
    pub rolling_force_n: f64,
    /// Axial (lateral) force F_y of Eq. (14), N. For guide and stable wheels this is vertical.
    pub axial_force_n: f64,
    /// Aligning moment M_z about +radial, N·m (Fiala/Adams/Chrono; not in the paper).
    pub aligning_moment_n_m: f64,
    /// Torque of the contact forces about the spin (+axial) axis, N·m:
    /// −F_x·R_e (the rolling force acts at the contact point, R_e below the wheel centre along
    /// −radial). A driving slip (s_x > 0) gives F_x > 0 and a torque that slows the spin.
    pub spin_torque_n_m: f64,
    /// Longitudinal slip s_x used (dimensionless).
    pub sx: f64,
    /// Sideslip s_y = tan α used (dimensionless).
    pub sy: f64,
    /// Friction coefficient μ of Eq. (11) at this slip.
    pub friction_coefficient: f64,
    /// Effective rolling radius R_e = R − δ used, m.
    pub effective_rolling_radius_m: f64,
}

impl ContactForces {
    /// The wear index per area of Eq. (25), N/m², for contact area `area_m2` (see
    /// [`crate::wear_power_per_area`]).
    #[inline]
    pub fn wear_power_per_area(&self, area_m2: f64) -> f64 {
        patch::wear_power_per_area(
            self.rolling_force_n,
            self.sx,
            self.axial_force_n,
            self.sy,
            area_m2,
        )
    }
}

/// A tyre with validated parameters: the pure force model of the crate.
///
/// Construction validates ([`Tyre::new`]); evaluation is infallible, allocation-free and takes
/// plain `f64` kinematics, so a vehicle model can call it 24 times per right-hand side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tyre {
    params: TyreParams,
}

impl Tyre {
    /// Validates `params` (see [`TyreParams::validate`]) and builds the tyre.
    pub fn new(params: TyreParams) -> Result<Self, TyreError> {
        params.validate()?;
        Ok(Self { params })
    }

    /// The parameters this tyre was built from.
    pub fn params(&self) -> &TyreParams {
        &self.params
    }

    /// Full evaluation: slip kinematics, radial force (Eq. 8), friction (Eq. 11) and the
    /// tangential forces (Eqs. 9, 14). Out of contact (δ ≤ 0) every force is zero; the slips are
    /// still reported.
    #[inline]
    pub fn forces(&self, kin: &ContactKinematics) -> ContactForces {
        let p = &self.params;
        let rolling_radius_m = kinematics::effective_rolling_radius(p.radius_m, kin.deflection_m);
        let slip =
            kinematics::slip_from_kinematics(kin, rolling_radius_m, p.low_speed_guard_m_per_s);
        let radial_force_n = fiala::radial_force(
            p.radial_stiffness_n_per_m,
            p.radial_damping_n_s_per_m,
            kin.deflection_m,
            kin.deflection_rate_m_per_s,
        );
        self.tangential(slip, radial_force_n, rolling_radius_m)
    }

    /// The slips of Eqs. (9), (13) for these kinematics (with the low-speed guard).
    #[inline]
    pub fn slip(&self, kin: &ContactKinematics) -> Slip {
        let p = &self.params;
        let rolling_radius_m = kinematics::effective_rolling_radius(p.radius_m, kin.deflection_m);
        kinematics::slip_from_kinematics(kin, rolling_radius_m, p.low_speed_guard_m_per_s)
    }

    /// Radial force of Eq. (8), N: k_z·δ + d_z·δ̇ in contact (δ > 0), never negative; 0 out of
    /// contact.
    #[inline]
    pub fn radial_force(&self, deflection_m: f64, deflection_rate_m_per_s: f64) -> f64 {
        fiala::radial_force(
            self.params.radial_stiffness_n_per_m,
            self.params.radial_damping_n_s_per_m,
            deflection_m,
            deflection_rate_m_per_s,
        )
    }

    /// Forces at a given slip and radial force F_r (N), for characteristic curves and steady-state
    /// studies. Negative or NaN F_r is treated as 0. The effective rolling radius (and the spin
    /// torque) use the static deflection F_r/k_z.
    #[inline]
    pub fn forces_from_slip(&self, slip: Slip, radial_force_n: f64) -> ContactForces {
        let p = &self.params;
        let radial_force_n = radial_force_n.max(0.0);
        let static_deflection_m = radial_force_n / p.radial_stiffness_n_per_m;
        let rolling_radius_m =
            kinematics::effective_rolling_radius(p.radius_m, static_deflection_m);
        self.tangential(slip, radial_force_n, rolling_radius_m)
    }

    /// Cornering stiffness C_α at radial force F_r, N/rad (constant or load-proportional).
    #[inline]
    pub fn cornering_stiffness_n_per_rad(&self, radial_force_n: f64) -> f64 {
        match self.params.cornering_stiffness_law {
            CorneringStiffnessLaw::Constant => self.params.cornering_stiffness_n_per_rad,
            CorneringStiffnessLaw::LoadProportional { nominal_load_n } => {
                self.params.cornering_stiffness_n_per_rad * radial_force_n / nominal_load_n
            }
        }
    }

    /// Contact-patch area of Eq. (26) at deflection δ (m), m² (see [`crate::contact_patch_area`]).
    #[inline]
    pub fn contact_patch_area(&self, deflection_m: f64) -> f64 {
        patch::contact_patch_area(self.params.radius_m, self.params.width_m, deflection_m)
    }

    /// Tangential forces for a slip and a non-negative radial force.
    #[inline]
    fn tangential(&self, slip: Slip, radial_force_n: f64, rolling_radius_m: f64) -> ContactForces {
        let p = &self.params;
        let friction_coefficient =
            fiala::friction_coefficient(p.static_friction, p.dynamic_friction, slip.magnitude());
        let mut res = ContactForces {
            radial_force_n,
            sx: slip.sx,
            sy: slip.sy,
            friction_coefficient,
            effective_rolling_radius_m: rolling_radius_m,
            ..ContactForces::default()
        };
        // No load (or a NaN load from NaN kinematics): no friction force.
        if radial_force_n <= 0.0 || radial_force_n.is_nan() {
            res.radial_force_n = 0.0;
            return res;
        }
        let mu_load_n = friction_coefficient * radial_force_n;
        let mut fx = fiala::longitudinal_force(slip.sx, mu_load_n, p.longitudinal_slip_stiffness_n);
        let (mut fy, mz) = fiala::lateral_force(
            slip.sy,
            mu_load_n,
            self.cornering_stiffness_n_per_rad(radial_force_n),
            p.width_m,
            p.lateral_law,
        );
        if p.combined_slip == CombinedSlip::FrictionEllipse {
            (fx, fy) = fiala::friction_ellipse(fx, fy, mu_load_n);
        }
        res.rolling_force_n = fx;
        res.axial_force_n = fy;
        res.aligning_moment_n_m = mz;
        res.spin_torque_n_m = -fx * rolling_radius_m;
        res
    }
}
