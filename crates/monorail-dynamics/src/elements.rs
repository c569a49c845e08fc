//! The built-in force elements: 6-axis bushing, air spring, point-to-point spring–damper,
//! traction rod and bump stop.
//!
//! All follow the [`crate::Wrench`] convention (load on the body of marker `j`, the opposite
//! on marker `i`'s body at the same point). Deflections are measured in the frame of marker
//! `i`. Every undamped characteristic derives from a potential, so an undamped system conserves
//! energy exactly (up to integration error):
//! - translation: `d = Rᵢᵀ(pⱼ − pᵢ)` (marker-i axes), potential `Σₐ ∫ fₐ(dₐ)`;
//! - rotation: `θ = 2·vec(qᵢ⁻¹ qⱼ)` (sign chosen so the scalar part is ≥ 0; equals the rotation
//!   vector to second order, `2 sin(φ/2)` about the axis for a finite angle φ), potential
//!   `Σₐ ∫ gₐ(θₐ)`; the moment on `j` is `−(w·g + v × g)` for `qᵢ⁻¹qⱼ = (w, v)`, which is the
//!   exact negative gradient of that potential, so large rotations remain conservative.
//!
//! Damping uses the exact time derivative of the deflection, so its power is `−ḋᵀCḋ ≤ 0`.

use nalgebra::{Matrix3, Vector3};

use crate::{
    Characteristic, DynamicsError, ElementStiffness, Wrench,
    body::{BodyKinematics, MarkerData},
};

/// A 6-axis rubber bushing: stiffness and damping along and about the axes of marker `i`,
/// with an optional preload.
#[derive(Debug, Clone, PartialEq)]
pub struct BushingParams {
    /// Restoring force along marker-i x, y, z vs displacement (N vs m).
    pub stiffness_n_per_m: [Characteristic; 3],
    /// Translational damping along marker-i x, y, z, N·s/m.
    pub damping_n_s_per_m: [f64; 3],
    /// Restoring moment about marker-i x, y, z vs rotation (N·m vs rad).
    pub rotational_stiffness_nm_per_rad: [Characteristic; 3],
    /// Rotational damping about marker-i x, y, z, N·m·s/rad.
    pub rotational_damping_nm_s_per_rad: [f64; 3],
    /// Force on the body of marker `j` at zero deflection, marker-i axes, N.
    pub preload_force_n: Vector3<f64>,
    /// Moment on the body of marker `j` at zero rotation, marker-i axes, N·m.
    pub preload_moment_nm: Vector3<f64>,
}

impl BushingParams {
    /// A linear bushing without preload.
    pub fn linear(
        stiffness_n_per_m: [f64; 3],
        damping_n_s_per_m: [f64; 3],
        rotational_stiffness_nm_per_rad: [f64; 3],
        rotational_damping_nm_s_per_rad: [f64; 3],
    ) -> BushingParams {
        BushingParams {
            stiffness_n_per_m: stiffness_n_per_m.map(Characteristic::Linear),
            damping_n_s_per_m,
            rotational_stiffness_nm_per_rad: rotational_stiffness_nm_per_rad
                .map(Characteristic::Linear),
            rotational_damping_nm_s_per_rad,
            preload_force_n: Vector3::zeros(),
            preload_moment_nm: Vector3::zeros(),
        }
    }
}

/// An air spring (secondary suspension): stiffness and damping in three directions of marker
/// `i` (x longitudinal, y lateral, z vertical by convention), plus the static load it carries.
///
/// Modelled as a translational bushing (Kelvin–Voigt per direction) with an optional small
/// rotational stiffness; a series-reservoir (Nishimura) model can be added as a
/// [`crate::UserElement`] with an extra state.
#[derive(Debug, Clone, PartialEq)]
pub struct AirSpringParams {
    /// Restoring force along marker-i x, y, z vs displacement (N vs m).
    pub stiffness_n_per_m: [Characteristic; 3],
    /// Damping along marker-i x, y, z, N·s/m.
    pub damping_n_s_per_m: [f64; 3],
    /// Rotational stiffness about marker-i x, y, z, N·m/rad (bellows tilt/torsion; often 0).
    pub rotational_stiffness_nm_per_rad: [f64; 3],
    /// Force on the body of marker `j` at zero deflection (the static load), marker-i axes, N.
    pub preload_force_n: Vector3<f64>,
}

/// A point-to-point spring–damper acting along the current line between the marker origins.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringDamperParams {
    /// Length at which the characteristic gives zero force, m.
    pub free_length_m: f64,
    /// Tension vs elongation `L − L₀` (N vs m).
    pub stiffness_n_per_m: Characteristic,
    /// Damping on the rate of length change, N·s/m.
    pub damping_n_s_per_m: f64,
    /// Tension at the free length, N (positive pulls the markers together).
    pub preload_n: f64,
}

/// A traction rod: an axial spring–damper along the current rod line between its two end
/// markers (the end rubbers' axial compliance lumped in). Only axial load is transmitted.
#[derive(Debug, Clone, PartialEq)]
pub struct TractionRodParams {
    /// Axial tension vs elongation (N vs m).
    pub axial_stiffness_n_per_m: Characteristic,
    /// Axial damping, N·s/m.
    pub axial_damping_n_s_per_m: f64,
    /// Unloaded length, m; `None` takes the distance between the markers at the nominal pose.
    pub free_length_m: Option<f64>,
}

/// A one-sided bump stop: when the displacement of marker `j` along `axis` (marker-i axes)
/// exceeds `gap_m`, a force pushes it back. It never pulls.
#[derive(Debug, Clone, PartialEq)]
pub struct BumpStopParams {
    /// Direction in marker-i axes in which the stop closes (need not be unit length).
    pub axis: Vector3<f64>,
    /// Free travel before contact, m (≥ 0).
    pub gap_m: f64,
    /// Contact force vs penetration beyond the gap (N vs m).
    pub stiffness_n_per_m: Characteristic,
    /// Damping while in contact, N·s/m (the total contact force is clipped at zero).
    pub damping_n_s_per_m: f64,
}

pub(crate) fn check_non_negative(
    item: &str,
    field: &'static str,
    value: f64,
) -> Result<(), DynamicsError> {
    if !value.is_finite() {
        return Err(DynamicsError::NonFiniteParameter { item: item.to_owned(), field, value });
    }
    if value < 0.0 {
        return Err(DynamicsError::NegativeParameter { item: item.to_owned(), field, value });
    }
    Ok(())
}

fn check_finite_vector(
    item: &str,
    field: &'static str,
    value: &Vector3<f64>,
) -> Result<(), DynamicsError> {
    match value.iter().find(|v| !v.is_finite()) {
        Some(&value) => {
            Err(DynamicsError::NonFiniteParameter { item: item.to_owned(), field, value })
        }
        None => Ok(()),
    }
}

/// Internal bushing (also used for air springs).
#[derive(Debug, Clone)]
pub(crate) struct Bushing {
    stiffness: [Characteristic; 3],
    damping: Vector3<f64>,
    rotational_stiffness: [Characteristic; 3],
    rotational_damping: Vector3<f64>,
    preload_force: Vector3<f64>,
    preload_moment: Vector3<f64>,
    /// Whether any rotational term is present (skips the quaternion algebra otherwise).
    rotational: bool,
}

impl Bushing {
    pub(crate) fn new(name: &str, params: BushingParams) -> Result<Bushing, DynamicsError> {
        for (field, c) in ["stiffness_n_per_m", "rotational_stiffness_nm_per_rad"]
            .iter()
            .zip([&params.stiffness_n_per_m, &params.rotational_stiffness_nm_per_rad])
        {
            for axis in c {
                axis.validate(name, field)?;
            }
        }
        for (field, c) in ["damping_n_s_per_m", "rotational_damping_nm_s_per_rad"]
            .iter()
            .zip([&params.damping_n_s_per_m, &params.rotational_damping_nm_s_per_rad])
        {
            for &axis in c {
                check_non_negative(name, field, axis)?;
            }
        }
        check_finite_vector(name, "preload_force_n", &params.preload_force_n)?;
        check_finite_vector(name, "preload_moment_nm", &params.preload_moment_nm)?;
        let rotational = params
            .rotational_stiffness_nm_per_rad
            .iter()
            .any(|c| !matches!(c, Characteristic::Linear(k) if *k == 0.0))
            || params.rotational_damping_nm_s_per_rad.iter().any(|&c| c != 0.0)
            || params.preload_moment_nm != Vector3::zeros();
        Ok(Bushing {
            stiffness: params.stiffness_n_per_m,
            damping: Vector3::from(params.damping_n_s_per_m),
            rotational_stiffness: params.rotational_stiffness_nm_per_rad,
            rotational_damping: Vector3::from(params.rotational_damping_nm_s_per_rad),
            preload_force: params.preload_force_n,
            preload_moment: params.preload_moment_nm,
            rotational,
        })
    }

    pub(crate) fn from_air_spring(
        name: &str,
        params: AirSpringParams,
    ) -> Result<Bushing, DynamicsError> {
        Bushing::new(
            name,
            BushingParams {
                stiffness_n_per_m: params.stiffness_n_per_m,
                damping_n_s_per_m: params.damping_n_s_per_m,
                rotational_stiffness_nm_per_rad: params
                    .rotational_stiffness_nm_per_rad
                    .map(Characteristic::Linear),
                rotational_damping_nm_s_per_rad: [0.0; 3],
                preload_force_n: params.preload_force_n,
                preload_moment_nm: Vector3::zeros(),
            },
        )
    }

    #[inline]
    fn evaluate(
        &self,
        marker_i: &MarkerData,
        marker_j: &MarkerData,
        kin: &[BodyKinematics],
    ) -> Wrench {
        let frame_i = marker_i.frame(&kin[marker_i.slot]);
        let point_j = marker_j.point(&kin[marker_j.slot]);
        let rot_i = &frame_i.rotation;
        let delta_p = point_j.position_m - frame_i.position_m;
        let delta_v = point_j.velocity_m_per_s - frame_i.velocity_m_per_s;
        // Deflection in marker-i axes and its exact time derivative (i-frame rotates).
        let d = rot_i.tr_mul(&delta_p);
        let omega_i_local = rot_i.tr_mul(&frame_i.omega_world);
        let d_dot = rot_i.tr_mul(&delta_v) - omega_i_local.cross(&d);
        let elastic = Vector3::new(
            self.stiffness[0].eval(d.x),
            self.stiffness[1].eval(d.y),
            self.stiffness[2].eval(d.z),
        );
        let force_local = self.preload_force - elastic - self.damping.component_mul(&d_dot);
        let mut moment_local = Vector3::zeros();
        if self.rotational {
            let body_j = &kin[marker_j.slot];
            let orientation_j = if marker_j.aligned {
                body_j.orientation
            } else {
                body_j.orientation * marker_j.local_orientation
            };
            let relative = frame_i.orientation.inverse() * orientation_j;
            let q = relative.quaternion();
            // Choose the hemisphere with w ≥ 0; the potential is even in q, so this is smooth.
            let (w, v) = if q.w >= 0.0 { (q.w, q.imag()) } else { (-q.w, -q.imag()) };
            let theta = 2.0 * v;
            let gradient = Vector3::new(
                self.rotational_stiffness[0].eval(theta.x),
                self.rotational_stiffness[1].eval(theta.y),
                self.rotational_stiffness[2].eval(theta.z),
            ) - self.preload_moment;
            let omega_rel_local = rot_i.tr_mul(&(body_j.omega_world - frame_i.omega_world));
            moment_local = -(w * gradient + v.cross(&gradient))
                - self.rotational_damping.component_mul(&omega_rel_local);
        }
        Wrench {
            force_n: rot_i * force_local,
            moment_nm: rot_i * moment_local,
            point_m: point_j.position_m,
        }
    }

    fn potential(
        &self,
        marker_i: &MarkerData,
        marker_j: &MarkerData,
        kin: &[BodyKinematics],
    ) -> f64 {
        let frame_i = marker_i.frame(&kin[marker_i.slot]);
        let point_j = marker_j.point(&kin[marker_j.slot]);
        let d = frame_i.rotation.tr_mul(&(point_j.position_m - frame_i.position_m));
        let mut energy = (0..3).map(|a| self.stiffness[a].potential(d[a])).sum::<f64>()
            - self.preload_force.dot(&d);
        if self.rotational {
            let frame_j = marker_j.frame(&kin[marker_j.slot]);
            let q = (frame_i.orientation.inverse() * frame_j.orientation).into_inner();
            let v = if q.w >= 0.0 { q.imag() } else { -q.imag() };
            let theta = 2.0 * v;
            energy += (0..3).map(|a| self.rotational_stiffness[a].potential(theta[a])).sum::<f64>()
                - self.preload_moment.dot(&theta);
        }
        energy
    }

    fn stiffness(&self) -> ElementStiffness {
        let max_k =
            |c: &[Characteristic; 3]| c.iter().fold(0.0, |a: f64, c| a.max(c.max_stiffness()));
        ElementStiffness {
            translational_n_per_m: max_k(&self.stiffness),
            rotational_nm_per_rad: max_k(&self.rotational_stiffness),
            translational_damping_n_s_per_m: self.damping.max(),
            rotational_damping_nm_s_per_rad: self.rotational_damping.max(),
        }
    }
}

/// Internal point-to-point element (spring–damper and traction rod).
#[derive(Debug, Clone)]
pub(crate) struct PointToPoint {
    free_length_m: f64,
    stiffness: Characteristic,
    damping: f64,
    preload_n: f64,
}

impl PointToPoint {
    pub(crate) fn new(
        name: &str,
        params: SpringDamperParams,
    ) -> Result<PointToPoint, DynamicsError> {
        check_non_negative(name, "free_length_m", params.free_length_m)?;
        params.stiffness_n_per_m.validate(name, "stiffness_n_per_m")?;
        check_non_negative(name, "damping_n_s_per_m", params.damping_n_s_per_m)?;
        if !params.preload_n.is_finite() {
            return Err(DynamicsError::NonFiniteParameter {
                item: name.to_owned(),
                field: "preload_n",
                value: params.preload_n,
            });
        }
        Ok(PointToPoint {
            free_length_m: params.free_length_m,
            stiffness: params.stiffness_n_per_m,
            damping: params.damping_n_s_per_m,
            preload_n: params.preload_n,
        })
    }

    pub(crate) fn from_traction_rod(
        name: &str,
        params: TractionRodParams,
        nominal_length_m: f64,
    ) -> Result<PointToPoint, DynamicsError> {
        PointToPoint::new(
            name,
            SpringDamperParams {
                free_length_m: params.free_length_m.unwrap_or(nominal_length_m),
                stiffness_n_per_m: params.axial_stiffness_n_per_m,
                damping_n_s_per_m: params.axial_damping_n_s_per_m,
                preload_n: 0.0,
            },
        )
    }

    #[inline]
    fn evaluate(
        &self,
        marker_i: &MarkerData,
        marker_j: &MarkerData,
        kin: &[BodyKinematics],
    ) -> Wrench {
        let point_i = marker_i.point(&kin[marker_i.slot]);
        let point_j = marker_j.point(&kin[marker_j.slot]);
        let delta_p = point_j.position_m - point_i.position_m;
        let length = delta_p.norm();
        // Coincident points have no line of action; a zero direction gives zero force there.
        let direction = if length > 0.0 { delta_p / length } else { Vector3::zeros() };
        let length_rate = direction.dot(&(point_j.velocity_m_per_s - point_i.velocity_m_per_s));
        let tension = self.preload_n
            + self.stiffness.eval(length - self.free_length_m)
            + self.damping * length_rate;
        Wrench {
            force_n: -tension * direction,
            moment_nm: Vector3::zeros(),
            point_m: point_j.position_m,
        }
    }

    fn potential(
        &self,
        marker_i: &MarkerData,
        marker_j: &MarkerData,
        kin: &[BodyKinematics],
    ) -> f64 {
        let point_i = marker_i.point(&kin[marker_i.slot]);
        let point_j = marker_j.point(&kin[marker_j.slot]);
        let length = (point_j.position_m - point_i.position_m).norm();
        self.stiffness.potential(length - self.free_length_m) + self.preload_n * length
    }

    fn stiffness(&self) -> ElementStiffness {
        // A tensioned spring also has a transverse (geometric) stiffness T/L; it is small for
        // suspension elements and bounded by the axial value unless the spring is very short.
        ElementStiffness {
            translational_n_per_m: self.stiffness.max_stiffness(),
            rotational_nm_per_rad: 0.0,
            translational_damping_n_s_per_m: self.damping,
            rotational_damping_nm_s_per_rad: 0.0,
        }
    }
}

/// Internal bump stop.
#[derive(Debug, Clone)]
pub(crate) struct BumpStop {
    axis: Vector3<f64>,
    gap_m: f64,
    stiffness: Characteristic,
    damping: f64,
}

impl BumpStop {
    pub(crate) fn new(name: &str, params: BumpStopParams) -> Result<BumpStop, DynamicsError> {
        check_finite_vector(name, "axis", &params.axis)?;
        let norm = params.axis.norm();
        if norm <= 1e-12 {
            return Err(DynamicsError::ZeroDirection { item: name.to_owned(), field: "axis" });
        }
        check_non_negative(name, "gap_m", params.gap_m)?;
        params.stiffness_n_per_m.validate(name, "stiffness_n_per_m")?;
        check_non_negative(name, "damping_n_s_per_m", params.damping_n_s_per_m)?;
        Ok(BumpStop {
            axis: params.axis / norm,
            gap_m: params.gap_m,
            stiffness: params.stiffness_n_per_m,
            damping: params.damping_n_s_per_m,
        })
    }

    #[inline]
    fn evaluate(
        &self,
        marker_i: &MarkerData,
        marker_j: &MarkerData,
        kin: &[BodyKinematics],
    ) -> Wrench {
        let frame_i = marker_i.frame(&kin[marker_i.slot]);
        let point_j = marker_j.point(&kin[marker_j.slot]);
        let delta_p = point_j.position_m - frame_i.position_m;
        let axis_world = frame_i.rotation * self.axis;
        let penetration = axis_world.dot(&delta_p) - self.gap_m;
        if penetration <= 0.0 {
            return Wrench { point_m: point_j.position_m, ..Wrench::ZERO };
        }
        // Rate of the axial deflection measured in the rotating i-frame.
        let relative_velocity = point_j.velocity_m_per_s
            - frame_i.velocity_m_per_s
            - frame_i.omega_world.cross(&delta_p);
        let rate = axis_world.dot(&relative_velocity);
        let push = (self.stiffness.eval(penetration) + self.damping * rate).max(0.0);
        Wrench {
            force_n: -push * axis_world,
            moment_nm: Vector3::zeros(),
            point_m: point_j.position_m,
        }
    }

    fn potential(
        &self,
        marker_i: &MarkerData,
        marker_j: &MarkerData,
        kin: &[BodyKinematics],
    ) -> f64 {
        let frame_i = marker_i.frame(&kin[marker_i.slot]);
        let point_j = marker_j.point(&kin[marker_j.slot]);
        let axis_world = frame_i.rotation * self.axis;
        let penetration = axis_world.dot(&(point_j.position_m - frame_i.position_m)) - self.gap_m;
        if penetration > 0.0 { self.stiffness.potential(penetration) } else { 0.0 }
    }

    fn stiffness(&self) -> ElementStiffness {
        ElementStiffness {
            translational_n_per_m: self.stiffness.max_stiffness(),
            rotational_nm_per_rad: 0.0,
            translational_damping_n_s_per_m: self.damping,
            rotational_damping_nm_s_per_rad: 0.0,
        }
    }
}

/// A built-in element with its two markers.
#[derive(Debug, Clone)]
pub(crate) struct BuiltinElement {
    pub(crate) markers: [usize; 2],
    pub(crate) kind: BuiltinKind,
}

/// The kinds of built-in elements (static dispatch).
///
/// The bushing variant is much larger than the others; boxing it would add a pointer chase
/// per element and right-hand side, and the elements live once in one `Vec`, so the size is
/// accepted.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub(crate) enum BuiltinKind {
    Bushing(Bushing),
    PointToPoint(PointToPoint),
    BumpStop(BumpStop),
}

impl BuiltinElement {
    #[inline]
    pub(crate) fn evaluate(&self, markers: &[MarkerData], kin: &[BodyKinematics]) -> Wrench {
        let marker_i = &markers[self.markers[0]];
        let marker_j = &markers[self.markers[1]];
        match &self.kind {
            BuiltinKind::Bushing(e) => e.evaluate(marker_i, marker_j, kin),
            BuiltinKind::PointToPoint(e) => e.evaluate(marker_i, marker_j, kin),
            BuiltinKind::BumpStop(e) => e.evaluate(marker_i, marker_j, kin),
        }
    }

    /// Elastic potential energy, J (the negative work of the undamped load from zero deflection).
    pub(crate) fn potential(&self, markers: &[MarkerData], kin: &[BodyKinematics]) -> f64 {
        let marker_i = &markers[self.markers[0]];
        let marker_j = &markers[self.markers[1]];
        match &self.kind {
            BuiltinKind::Bushing(e) => e.potential(marker_i, marker_j, kin),
            BuiltinKind::PointToPoint(e) => e.potential(marker_i, marker_j, kin),
            BuiltinKind::BumpStop(e) => e.potential(marker_i, marker_j, kin),
        }
    }

    /// Largest tangent stiffness and damping as 3×3 matrices in ground axes at the given
    /// kinematics (for the step bound): `[K_t, C_t, K_r, C_r]`.
    pub(crate) fn directional(
        &self,
        markers: &[MarkerData],
        kin: &[BodyKinematics],
    ) -> [Matrix3<f64>; 4] {
        let marker_i = &markers[self.markers[0]];
        let marker_j = &markers[self.markers[1]];
        let frame_i = marker_i.frame(&kin[marker_i.slot]);
        let along = |axis: Vector3<f64>, value: f64| value * axis * axis.transpose();
        match &self.kind {
            BuiltinKind::Bushing(e) => {
                let rotate = |diag: Vector3<f64>| {
                    frame_i.rotation * Matrix3::from_diagonal(&diag) * frame_i.rotation.transpose()
                };
                let max_k = |c: &[Characteristic; 3]| {
                    Vector3::new(c[0].max_stiffness(), c[1].max_stiffness(), c[2].max_stiffness())
                };
                [
                    rotate(max_k(&e.stiffness)),
                    rotate(e.damping),
                    rotate(max_k(&e.rotational_stiffness)),
                    rotate(e.rotational_damping),
                ]
            }
            BuiltinKind::PointToPoint(e) => {
                let point_j = marker_j.point(&kin[marker_j.slot]);
                let line = point_j.position_m - frame_i.position_m;
                let n = line.try_normalize(0.0).unwrap_or_else(Vector3::x);
                [
                    along(n, e.stiffness.max_stiffness()),
                    along(n, e.damping),
                    Matrix3::zeros(),
                    Matrix3::zeros(),
                ]
            }
            BuiltinKind::BumpStop(e) => {
                let n = frame_i.rotation * e.axis;
                [
                    along(n, e.stiffness.max_stiffness()),
                    along(n, e.damping),
                    Matrix3::zeros(),
                    Matrix3::zeros(),
                ]
            }
        }
    }

    pub(crate) fn stiffness(&self) -> ElementStiffness {
        match &self.kind {
            BuiltinKind::Bushing(e) => e.stiffness(),
            BuiltinKind::PointToPoint(e) => e.stiffness(),
            BuiltinKind::BumpStop(e) => e.stiffness(),
        }
    }
}

/// The law of a built-in element as built, for describing a model to other codes
/// ([`crate::MultibodySystem::element_law`]). An air spring is a [`BushingParams`] with zero
/// rotational damping and no preload moment; a traction rod is a [`SpringDamperParams`] with
/// its free length resolved and no preload.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // built once per element for a description, never stored
pub enum ElementLaw {
    /// A 6-axis bushing or an air spring (module docs: deflection in marker-i axes, rotation
    /// `θ = 2·vec(qᵢ⁻¹ qⱼ)`, load on `j` at the point of marker `j`).
    Bushing(BushingParams),
    /// A point-to-point spring–damper or traction rod along the current line of the markers.
    PointToPoint(SpringDamperParams),
    /// A one-sided bump stop (its axis normalised).
    BumpStop(BumpStopParams),
}

impl BuiltinElement {
    /// The element's law (see [`ElementLaw`]).
    pub(crate) fn law(&self) -> ElementLaw {
        match &self.kind {
            BuiltinKind::Bushing(e) => ElementLaw::Bushing(BushingParams {
                stiffness_n_per_m: e.stiffness.clone(),
                damping_n_s_per_m: e.damping.into(),
                rotational_stiffness_nm_per_rad: e.rotational_stiffness.clone(),
                rotational_damping_nm_s_per_rad: e.rotational_damping.into(),
                preload_force_n: e.preload_force,
                preload_moment_nm: e.preload_moment,
            }),
            BuiltinKind::PointToPoint(e) => ElementLaw::PointToPoint(SpringDamperParams {
                free_length_m: e.free_length_m,
                stiffness_n_per_m: e.stiffness.clone(),
                damping_n_s_per_m: e.damping,
                preload_n: e.preload_n,
            }),
            BuiltinKind::BumpStop(e) => ElementLaw::BumpStop(BumpStopParams {
                axis: e.axis,
                gap_m: e.gap_m,
                stiffness_n_per_m: e.stiffness.clone(),
                damping_n_s_per_m: e.damping,
            }),
        }
    }
}
