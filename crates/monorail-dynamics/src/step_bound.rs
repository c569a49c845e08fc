//! An estimate (with margin) of the fastest eigenvalue of a [`MultibodySystem`] from its
//! element stiffnesses, for choosing a stable explicit step (see [`crate::rk4_stable_step_s`]).
//!
//! At the reference pose, each element's largest tangent stiffness and damping are taken as
//! 3×3 matrices in ground axes: along the axes of a bushing or air spring, along the line of a
//! spring–damper or traction rod, along the axis of a bump stop, isotropic for a user element
//! ([`crate::UserElement::stiffness`]). For each body they are summed into a translational
//! stiffness `K_t = Σ K` and a rotational one `K_θ = Σ ([r]× K [r]×ᵀ + K_r)` about the centre
//! of mass (`r` from the centre of mass to the element's marker), likewise for damping. The
//! stiffness rates are `2·λmax(K_t)/m` and `2·λmax(J⁻¹K_θ)` (ground-frame inertia `J`); the
//! factor 2 is Gershgorin's bound for the coupling to the neighbouring bodies ("stiffness over
//! the smaller mass"). The bound of each row is that of the oscillator `s² + c s + k`,
//! `|λ| ≤ c/2 + √(c²/4 + k)`, and the result is the largest over bodies.
//!
//! The estimate neglects the translation–rotation coupling inside a body, so it is not a proof;
//! it is exact up to √2 for one element on one body and a few tens of per cent above the
//! fastest mode of typical suspensions (the tests check it against modal analysis).

use nalgebra::{Matrix3, UnitQuaternion};

use crate::{
    BodyId, ElementId, MultibodySystem, UserElement,
    body::BodyKinematics,
    system::{ElementSlot, body_kinematics},
};

/// Result of [`MultibodySystem::explicit_step_bound`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepBoundReport {
    /// Estimate (with margin) of the largest eigenvalue modulus of the linearised system,
    /// rad/s.
    pub max_eigenvalue_rad_per_s: f64,
    /// The body whose row gives the bound.
    pub limiting_body: BodyId,
    /// Whether the bound comes from rotation (otherwise translation).
    pub rotational: bool,
    /// The element contributing most to the limiting body's row (`None` if no element acts).
    pub limiting_element: Option<ElementId>,
}

impl<U: UserElement> MultibodySystem<U> {
    /// Estimates the fastest eigenvalue from the element stiffnesses at the reference state
    /// (module docs). Use with [`crate::rk4_stable_step_s`] to get a step size: a 10× stiffer
    /// parameter set then gives a √10 shorter step instead of a silent blow-up.
    pub fn explicit_step_bound(&self) -> StepBoundReport {
        let n = self.n_bodies();
        let mut kin = vec![BodyKinematics::REST; n + 1];
        for k in 0..n {
            kin[k + 1] = body_kinematics(&self.reference_state, k);
        }
        // Per body: translational and rotational stiffness and damping matrices (ground axes).
        let mut sums = vec![[Matrix3::<f64>::zeros(); 4]; n];
        let mut strongest: Vec<(f64, Option<ElementId>)> = vec![(0.0, None); n];
        for (e_idx, entry) in self.elements.iter().enumerate() {
            let id = ElementId(u32::try_from(e_idx).expect("invariant: < 2^32 elements"));
            let [k_t, c_t, k_r, c_r] = match entry.slot {
                ElementSlot::Builtin(k) => self.builtins[k].directional(&self.markers, &kin),
                ElementSlot::User(k) => {
                    let s = self.users[k].stiffness();
                    let iso = Matrix3::identity();
                    [
                        s.translational_n_per_m * iso,
                        s.translational_damping_n_s_per_m * iso,
                        s.rotational_nm_per_rad * iso,
                        s.rotational_damping_nm_s_per_rad * iso,
                    ]
                }
            };
            for &m_idx in &entry.markers {
                let marker = &self.markers[m_idx];
                let Some(b) = marker.slot.checked_sub(1) else { continue };
                let arm = (kin[marker.slot].rotation * marker.local_position_m).cross_matrix();
                let contribution = [
                    k_t,
                    c_t,
                    arm * k_t * arm.transpose() + k_r,
                    arm * c_t * arm.transpose() + c_r,
                ];
                for k in 0..4 {
                    sums[b][k] += contribution[k];
                }
                let own = self.row_bound(b, &kin[marker.slot].orientation, &contribution).0;
                if own > strongest[b].0 {
                    strongest[b] = (own, Some(id));
                }
            }
        }
        let mut report = StepBoundReport {
            max_eigenvalue_rad_per_s: 0.0,
            limiting_body: BodyId::GROUND,
            rotational: false,
            limiting_element: None,
        };
        for b in 0..n {
            let (bound, rotational) = self.row_bound(b, &kin[b + 1].orientation, &sums[b]);
            if bound > report.max_eigenvalue_rad_per_s {
                report = StepBoundReport {
                    max_eigenvalue_rad_per_s: bound,
                    limiting_body: BodyId::from_free_index(b),
                    rotational,
                    limiting_element: strongest[b].1,
                };
            }
        }
        report
    }

    /// Eigenvalue bound of body `b`'s rows for the matrices `[K_t, C_t, K_θ, C_θ]`, and whether
    /// the rotational row is the larger.
    fn row_bound(
        &self,
        b: usize,
        orientation: &UnitQuaternion<f64>,
        m: &[Matrix3<f64>; 4],
    ) -> (f64, bool) {
        let body = &self.bodies[b];
        let rotation = orientation.to_rotation_matrix().into_inner();
        let inertia = rotation * body.inertia * rotation.transpose();
        // λmax(J⁻¹K) = λmax(L⁻¹ K L⁻ᵀ) with J = L Lᵀ.
        let l_inv = inertia
            .cholesky()
            .and_then(|c| c.l().try_inverse())
            .expect("invariant: the inertia tensor is positive definite");
        let rate = |k: &Matrix3<f64>| (l_inv * k * l_inv.transpose()).symmetric_eigenvalues().max();
        let translation = oscillator_bound(
            2.0 * m[0].symmetric_eigenvalues().max() / body.mass_kg,
            2.0 * m[1].symmetric_eigenvalues().max() / body.mass_kg,
        );
        let rotation_bound = oscillator_bound(2.0 * rate(&m[2]), 2.0 * rate(&m[3]));
        (translation.max(rotation_bound), rotation_bound > translation)
    }
}

/// `c/2 + √(c²/4 + k)`: the largest root modulus of `s² + c s + k` is at most this.
fn oscillator_bound(k: f64, c: f64) -> f64 {
    let c = c.max(0.0);
    0.5 * c + (0.25 * c * c + k.max(0.0)).sqrt()
}
