//! [`SystemBuilder`] and [`MultibodySystem`]: assembling bodies, markers and force elements, and
//! the Newton–Euler right-hand side that implements [`OdeSystem`].
//!
//! Equations of motion of free body k (centre of mass `r`, orientation `q`, ground-frame
//! velocity `v`, body-frame angular velocity `ω`, mass `m`, body-frame inertia `J`):
//! ```text
//! ṙ = v,   q̇ = ½ q ⊗ (0, ω),   m v̇ = m g + Σ F,   J ω̇ = Rᵀ Σ M − ω × J ω
//! ```
//! with `Σ F`, `Σ M` (ground axes, about the centre of mass) summed over all force elements;
//! `ω × Jω` is the gyroscopic term. The quaternion is normalised when read.

use std::collections::HashMap;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::{
    AirSpringParams, BodyId, BodyParams, BodyState, BumpStopParams, BushingParams, DynamicsError,
    ElementInput, ElementStiffness, ExtraStates, MarkerId, MarkerKinematics, MarkerParams,
    NoUserElement, OdeSystem, STATES_PER_BODY, SpringDamperParams, StateCheck, TractionRodParams,
    UserElement, Wrench,
    body::{BodyData, BodyKinematics, MarkerData},
    elements::{BuiltinElement, BuiltinKind, BumpStop, Bushing, PointToPoint},
};

/// Standard gravity, m/s² (ISO 80000-3).
pub const STANDARD_GRAVITY_M_PER_S2: f64 = 9.806_65;

/// Identifies a force element of a [`MultibodySystem`] (built-in or user), in order of addition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ElementId(pub(crate) u32);

impl ElementId {
    /// Index of the element in order of addition.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Which storage an element lives in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ElementSlot {
    Builtin(usize),
    User(usize),
}

/// Name, kind and storage of one element.
#[derive(Debug, Clone)]
pub(crate) struct ElementEntry {
    pub(crate) name: String,
    pub(crate) kind: &'static str,
    pub(crate) slot: ElementSlot,
    /// Marker indices `[i, j]`.
    pub(crate) markers: [usize; 2],
}

/// Net load on a body from all force elements (gravity excluded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyLoad {
    /// Resultant force, N, ground axes.
    pub force_n: Vector3<f64>,
    /// Resultant moment about the body's centre of mass (the ground: about the origin), N·m,
    /// ground axes.
    pub moment_nm: Vector3<f64>,
}

impl BodyLoad {
    /// No load.
    pub const ZERO: BodyLoad =
        BodyLoad { force_n: Vector3::new(0.0, 0.0, 0.0), moment_nm: Vector3::new(0.0, 0.0, 0.0) };
}

/// Limits beyond which [`OdeSystem::check_state`] reports divergence. Displacement and rotation
/// are measured from the reference state ([`MultibodySystem::set_reference_state`], by default
/// the nominal pose). Use `f64::INFINITY` for "no limit".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DivergenceLimits {
    /// Largest allowed distance of any centre of mass from its reference position, m.
    pub max_displacement_m: f64,
    /// Largest allowed rotation angle of any body from its reference orientation, rad.
    pub max_rotation_rad: f64,
    /// Largest allowed speed of any centre of mass, m/s.
    pub max_speed_m_per_s: f64,
    /// Largest allowed angular speed of any body, rad/s.
    pub max_angular_speed_rad_per_s: f64,
}

impl DivergenceLimits {
    /// No limits (every finite state is accepted).
    pub const NONE: DivergenceLimits = DivergenceLimits {
        max_displacement_m: f64::INFINITY,
        max_rotation_rad: f64::INFINITY,
        max_speed_m_per_s: f64::INFINITY,
        max_angular_speed_rad_per_s: f64::INFINITY,
    };
}

/// Assembles a [`MultibodySystem`]. `U` is the type of user elements ([`NoUserElement`] if none).
#[derive(Debug, Clone)]
pub struct SystemBuilder<U = NoUserElement> {
    bodies: Vec<BodyData>,
    markers: Vec<MarkerData>,
    builtins: Vec<BuiltinElement>,
    users: Vec<U>,
    elements: Vec<ElementEntry>,
    extra_initial: Vec<f64>,
    gravity_m_per_s2: Vector3<f64>,
    body_names: HashMap<String, BodyId>,
    marker_names: HashMap<String, MarkerId>,
    element_names: HashMap<String, ElementId>,
}

impl<U: UserElement> Default for SystemBuilder<U> {
    fn default() -> Self {
        SystemBuilder::new()
    }
}

impl<U: UserElement> SystemBuilder<U> {
    /// An empty system with standard gravity along −z.
    pub fn new() -> SystemBuilder<U> {
        SystemBuilder {
            bodies: Vec::new(),
            markers: Vec::new(),
            builtins: Vec::new(),
            users: Vec::new(),
            elements: Vec::new(),
            extra_initial: Vec::new(),
            gravity_m_per_s2: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_M_PER_S2),
            body_names: HashMap::new(),
            marker_names: HashMap::new(),
            element_names: HashMap::new(),
        }
    }

    /// Sets the gravitational acceleration, m/s², ground axes (zero vector: no gravity).
    pub fn set_gravity(&mut self, gravity_m_per_s2: Vector3<f64>) -> &mut Self {
        self.gravity_m_per_s2 = gravity_m_per_s2;
        self
    }

    /// Adds a free rigid body (6 DOF).
    pub fn add_body(&mut self, params: BodyParams) -> Result<BodyId, DynamicsError> {
        params.validate()?;
        if self.body_names.contains_key(&params.name) || params.name == "ground" {
            return Err(DynamicsError::DuplicateName { name: params.name });
        }
        let id = BodyId::from_free_index(self.bodies.len());
        let inverse_inertia = params
            .inertia_kg_m2
            .try_inverse()
            .expect("invariant: a positive definite inertia tensor is invertible");
        self.body_names.insert(params.name.clone(), id);
        self.bodies.push(BodyData {
            name: params.name,
            mass_kg: params.mass_kg,
            inertia: params.inertia_kg_m2,
            inverse_inertia,
            nominal_position_m: params.position_m,
            nominal_orientation: params.orientation,
        });
        Ok(id)
    }

    /// Adds a marker given relative to its body's centre of mass in body axes.
    pub fn add_marker(&mut self, params: MarkerParams) -> Result<MarkerId, DynamicsError> {
        let slot = self.body_slot(params.body)?;
        if self.marker_names.contains_key(&params.name) {
            return Err(DynamicsError::DuplicateName { name: params.name });
        }
        for value in params.position_m.iter().chain(params.orientation.coords.iter()) {
            if !value.is_finite() {
                return Err(DynamicsError::NonFiniteParameter {
                    item: params.name,
                    field: "position_m/orientation",
                    value: *value,
                });
            }
        }
        let id = MarkerId(u32::try_from(self.markers.len()).expect("invariant: < 2^32 markers"));
        self.marker_names.insert(params.name.clone(), id);
        let aligned = params.orientation.angle() == 0.0;
        self.markers.push(MarkerData {
            name: params.name,
            slot,
            local_position_m: params.position_m,
            local_rotation: params.orientation.to_rotation_matrix().into_inner(),
            local_orientation: params.orientation,
            aligned,
        });
        Ok(id)
    }

    /// Adds a marker on `body` given by its position and orientation in the ground frame at
    /// the body's nominal pose (convenient when geometry is drawn in one vehicle frame).
    pub fn add_marker_at(
        &mut self,
        body: BodyId,
        name: &str,
        position_ground_m: Vector3<f64>,
        orientation_ground: UnitQuaternion<f64>,
    ) -> Result<MarkerId, DynamicsError> {
        let (position_m, orientation) = match body.free_index() {
            None => (position_ground_m, orientation_ground),
            Some(k) => {
                let body_data = self
                    .bodies
                    .get(k)
                    .ok_or(DynamicsError::UnknownId { kind: "body", idx: body.0 as usize })?;
                let inverse = body_data.nominal_orientation.inverse();
                (
                    inverse * (position_ground_m - body_data.nominal_position_m),
                    inverse * orientation_ground,
                )
            }
        };
        self.add_marker(MarkerParams { name: name.to_owned(), body, position_m, orientation })
    }

    /// Adds a 6-axis bushing between markers `i` and `j`.
    pub fn add_bushing(
        &mut self,
        name: &str,
        i: MarkerId,
        j: MarkerId,
        params: BushingParams,
    ) -> Result<ElementId, DynamicsError> {
        let kind = BuiltinKind::Bushing(Bushing::new(name, params)?);
        self.push_builtin(name, "bushing", i, j, kind)
    }

    /// Adds an air spring between markers `i` (usually the lower body) and `j`.
    pub fn add_air_spring(
        &mut self,
        name: &str,
        i: MarkerId,
        j: MarkerId,
        params: AirSpringParams,
    ) -> Result<ElementId, DynamicsError> {
        let kind = BuiltinKind::Bushing(Bushing::from_air_spring(name, params)?);
        self.push_builtin(name, "air spring", i, j, kind)
    }

    /// Adds a point-to-point spring–damper between the origins of markers `i` and `j`.
    pub fn add_spring_damper(
        &mut self,
        name: &str,
        i: MarkerId,
        j: MarkerId,
        params: SpringDamperParams,
    ) -> Result<ElementId, DynamicsError> {
        let kind = BuiltinKind::PointToPoint(PointToPoint::new(name, params)?);
        self.push_builtin(name, "spring-damper", i, j, kind)
    }

    /// Adds a traction rod between the origins of markers `i` and `j`.
    pub fn add_traction_rod(
        &mut self,
        name: &str,
        i: MarkerId,
        j: MarkerId,
        params: TractionRodParams,
    ) -> Result<ElementId, DynamicsError> {
        let nominal = self.nominal_marker_position(i)? - self.nominal_marker_position(j)?;
        let kind = BuiltinKind::PointToPoint(PointToPoint::from_traction_rod(
            name,
            params,
            nominal.norm(),
        )?);
        self.push_builtin(name, "traction rod", i, j, kind)
    }

    /// Adds a one-sided bump stop between markers `i` and `j`.
    pub fn add_bump_stop(
        &mut self,
        name: &str,
        i: MarkerId,
        j: MarkerId,
        params: BumpStopParams,
    ) -> Result<ElementId, DynamicsError> {
        let kind = BuiltinKind::BumpStop(BumpStop::new(name, params)?);
        self.push_builtin(name, "bump stop", i, j, kind)
    }

    /// Adds a user element (see [`UserElement`]); its markers are taken from
    /// [`UserElement::markers`].
    pub fn add_user_element(&mut self, name: &str, element: U) -> Result<ElementId, DynamicsError> {
        let [i, j] = element.markers();
        let markers = self.check_element(name, i, j)?;
        let id = self.register_element(name)?;
        self.elements.push(ElementEntry {
            name: name.to_owned(),
            kind: "user",
            slot: ElementSlot::User(self.users.len()),
            markers,
        });
        self.users.push(element);
        Ok(id)
    }

    /// Appends `initial.len()` extra first-order states (e.g. wheel spins) with the given
    /// initial values. Their derivatives are written by user elements.
    pub fn add_extra_states(&mut self, initial: &[f64]) -> ExtraStates {
        let start = self.extra_initial.len();
        self.extra_initial.extend_from_slice(initial);
        ExtraStates { start, len: initial.len() }
    }

    /// Finishes the system.
    pub fn build(self) -> Result<MultibodySystem<U>, DynamicsError> {
        let n_bodies = self.bodies.len();
        let mut system = MultibodySystem {
            kinematics: vec![BodyKinematics::REST; n_bodies + 1],
            loads: vec![BodyLoad::ZERO; n_bodies + 1],
            marker_scratch: Vec::new(),
            reference_state: Vec::new(),
            limits: DivergenceLimits::NONE,
            user_markers: self.users.iter().map(|u| u.markers().map(|m| m.index())).collect(),
            bodies: self.bodies,
            markers: self.markers,
            builtins: self.builtins,
            users: self.users,
            elements: self.elements,
            extra_initial: self.extra_initial,
            gravity_m_per_s2: self.gravity_m_per_s2,
            body_names: self.body_names,
            marker_names: self.marker_names,
            element_names: self.element_names,
        };
        system.reference_state = system.initial_state();
        Ok(system)
    }

    fn body_slot(&self, body: BodyId) -> Result<usize, DynamicsError> {
        let slot = body.0 as usize;
        if slot > self.bodies.len() {
            return Err(DynamicsError::UnknownId { kind: "body", idx: slot });
        }
        Ok(slot)
    }

    fn nominal_marker_position(&self, marker: MarkerId) -> Result<Vector3<f64>, DynamicsError> {
        let data = self
            .markers
            .get(marker.index())
            .ok_or(DynamicsError::UnknownId { kind: "marker", idx: marker.index() })?;
        Ok(match data.slot {
            0 => data.local_position_m,
            slot => {
                let body = &self.bodies[slot - 1];
                body.nominal_position_m + body.nominal_orientation * data.local_position_m
            }
        })
    }

    fn check_element(
        &self,
        name: &str,
        i: MarkerId,
        j: MarkerId,
    ) -> Result<[usize; 2], DynamicsError> {
        let slot_of = |m: MarkerId| {
            self.markers
                .get(m.index())
                .map(|d| d.slot)
                .ok_or(DynamicsError::UnknownId { kind: "marker", idx: m.index() })
        };
        let (slot_i, slot_j) = (slot_of(i)?, slot_of(j)?);
        if slot_i == slot_j {
            let body = match slot_i {
                0 => "ground".to_owned(),
                slot => self.bodies[slot - 1].name.clone(),
            };
            return Err(DynamicsError::ElementOnOneBody { element: name.to_owned(), body });
        }
        Ok([i.index(), j.index()])
    }

    fn register_element(&mut self, name: &str) -> Result<ElementId, DynamicsError> {
        if self.element_names.contains_key(name) {
            return Err(DynamicsError::DuplicateName { name: name.to_owned() });
        }
        let id = ElementId(u32::try_from(self.elements.len()).expect("invariant: < 2^32 elements"));
        self.element_names.insert(name.to_owned(), id);
        Ok(id)
    }

    fn push_builtin(
        &mut self,
        name: &str,
        kind_name: &'static str,
        i: MarkerId,
        j: MarkerId,
        kind: BuiltinKind,
    ) -> Result<ElementId, DynamicsError> {
        let markers = self.check_element(name, i, j)?;
        let id = self.register_element(name)?;
        self.elements.push(ElementEntry {
            name: name.to_owned(),
            kind: kind_name,
            slot: ElementSlot::Builtin(self.builtins.len()),
            markers,
        });
        self.builtins.push(BuiltinElement { markers, kind });
        Ok(id)
    }
}

/// A rigid multibody system: free bodies, markers, force elements and extra states, with the
/// Newton–Euler right-hand side ([`OdeSystem`]).
///
/// State layout (one contiguous `Vec<f64>`): for each free body `k` in order of addition, a
/// block of [`STATES_PER_BODY`] entries at `k·13` (offsets in [`BodyState`]), then the extra
/// states. [`OdeSystem::rhs`] allocates nothing.
#[derive(Debug, Clone)]
pub struct MultibodySystem<U = NoUserElement> {
    pub(crate) bodies: Vec<BodyData>,
    pub(crate) markers: Vec<MarkerData>,
    pub(crate) builtins: Vec<BuiltinElement>,
    pub(crate) users: Vec<U>,
    pub(crate) user_markers: Vec<[usize; 2]>,
    pub(crate) elements: Vec<ElementEntry>,
    pub(crate) extra_initial: Vec<f64>,
    pub(crate) gravity_m_per_s2: Vector3<f64>,
    body_names: HashMap<String, BodyId>,
    marker_names: HashMap<String, MarkerId>,
    element_names: HashMap<String, ElementId>,
    /// Scratch: kinematics per slot (0 = ground).
    kinematics: Vec<BodyKinematics>,
    /// Scratch: element loads per slot (0 = ground reaction).
    loads: Vec<BodyLoad>,
    /// Scratch for [`MultibodySystem::element_wrenches_into`].
    marker_scratch: Vec<f64>,
    pub(crate) reference_state: Vec<f64>,
    pub(crate) limits: DivergenceLimits,
}

impl<U: UserElement> MultibodySystem<U> {
    /// Number of free bodies.
    pub fn n_bodies(&self) -> usize {
        self.bodies.len()
    }

    /// Number of extra first-order states.
    pub fn n_extra_states(&self) -> usize {
        self.extra_initial.len()
    }

    /// Number of force elements (built-in and user).
    pub fn n_elements(&self) -> usize {
        self.elements.len()
    }

    /// Index in the state vector where the extra states begin.
    pub fn extra_state_offset(&self) -> usize {
        STATES_PER_BODY * self.bodies.len()
    }

    /// Index in the state vector where the block of `body` begins (`None` for the ground).
    pub fn body_state_offset(&self, body: BodyId) -> Option<usize> {
        body.free_index().filter(|&k| k < self.bodies.len()).map(|k| k * STATES_PER_BODY)
    }

    /// Gravitational acceleration, m/s², ground axes.
    pub fn gravity_m_per_s2(&self) -> Vector3<f64> {
        self.gravity_m_per_s2
    }

    /// The body called `name`, if any ("ground" is the ground).
    pub fn body_id(&self, name: &str) -> Option<BodyId> {
        if name == "ground" { Some(BodyId::GROUND) } else { self.body_names.get(name).copied() }
    }

    /// The marker called `name`, if any.
    pub fn marker_id(&self, name: &str) -> Option<MarkerId> {
        self.marker_names.get(name).copied()
    }

    /// The element called `name`, if any.
    pub fn element_id(&self, name: &str) -> Option<ElementId> {
        self.element_names.get(name).copied()
    }

    /// Name of a body ("ground" for the ground). Panics on an id from another system.
    pub fn body_name(&self, body: BodyId) -> &str {
        match body.free_index() {
            None => "ground",
            Some(k) => &self.bodies[k].name,
        }
    }

    /// Name of a marker.
    pub fn marker_name(&self, marker: MarkerId) -> &str {
        &self.markers[marker.index()].name
    }

    /// Name of an element.
    pub fn element_name(&self, element: ElementId) -> &str {
        &self.elements[element.index()].name
    }

    /// Kind of an element: `"bushing"`, `"air spring"`, `"spring-damper"`, `"traction rod"`,
    /// `"bump stop"` or `"user"`.
    pub fn element_kind(&self, element: ElementId) -> &'static str {
        self.elements[element.index()].kind
    }

    /// The two bodies `[i, j]` an element connects.
    pub fn element_bodies(&self, element: ElementId) -> [BodyId; 2] {
        self.elements[element.index()]
            .markers
            .map(|m| BodyId(u32::try_from(self.markers[m].slot).expect("invariant: small slot")))
    }

    /// Stiffness and damping of an element as used by the step bound.
    pub fn element_stiffness(&self, element: ElementId) -> ElementStiffness {
        match self.elements[element.index()].slot {
            ElementSlot::Builtin(k) => self.builtins[k].stiffness(),
            ElementSlot::User(k) => self.users[k].stiffness(),
        }
    }

    /// Mass of a free body, kg (0 for the ground).
    pub fn body_mass_kg(&self, body: BodyId) -> f64 {
        body.free_index().map_or(0.0, |k| self.bodies[k].mass_kg)
    }

    /// Inertia tensor of a free body about its centre of mass, body axes, kg·m².
    pub fn body_inertia_kg_m2(&self, body: BodyId) -> Matrix3<f64> {
        body.free_index().map_or(Matrix3::zeros(), |k| self.bodies[k].inertia)
    }

    /// The user elements, in order of addition.
    pub fn user_elements(&self) -> &[U] {
        &self.users
    }

    /// The state at the nominal pose: nominal positions and orientations, zero velocities,
    /// initial extra states.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut y = vec![0.0; self.n_states()];
        for (k, body) in self.bodies.iter().enumerate() {
            let o = k * STATES_PER_BODY;
            y[o..o + 3].copy_from_slice(body.nominal_position_m.as_slice());
            let q = body.nominal_orientation.quaternion();
            y[o + 3..o + 7].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        }
        let offset = self.extra_state_offset();
        y[offset..].copy_from_slice(&self.extra_initial);
        y
    }

    /// Sets the divergence limits checked by [`OdeSystem::check_state`].
    pub fn set_divergence_limits(&mut self, limits: DivergenceLimits) {
        self.limits = limits;
    }

    /// The divergence limits.
    pub fn divergence_limits(&self) -> DivergenceLimits {
        self.limits
    }

    /// Sets the state that displacement and rotation limits are measured from (e.g. the static
    /// equilibrium).
    pub fn set_reference_state(&mut self, y: &[f64]) -> Result<(), DynamicsError> {
        self.check_len(y)?;
        self.reference_state.copy_from_slice(y);
        Ok(())
    }

    /// Centre-of-mass position (ground frame, m) and orientation of `body` in state `y`.
    pub fn body_pose(&self, y: &[f64], body: BodyId) -> (Vector3<f64>, UnitQuaternion<f64>) {
        match self.body_state_offset(body) {
            None => (Vector3::zeros(), UnitQuaternion::identity()),
            Some(o) => (
                Vector3::new(y[o], y[o + 1], y[o + 2]),
                UnitQuaternion::new_normalize(Quaternion::new(
                    y[o + 3],
                    y[o + 4],
                    y[o + 5],
                    y[o + 6],
                )),
            ),
        }
    }

    /// Centre-of-mass velocity (ground axes, m/s) and angular velocity (body axes, rad/s).
    pub fn body_velocity(&self, y: &[f64], body: BodyId) -> (Vector3<f64>, Vector3<f64>) {
        match self.body_state_offset(body) {
            None => (Vector3::zeros(), Vector3::zeros()),
            Some(o) => (
                Vector3::new(y[o + 7], y[o + 8], y[o + 9]),
                Vector3::new(y[o + 10], y[o + 11], y[o + 12]),
            ),
        }
    }

    /// Writes a body's pose into `y` (the ground is ignored).
    pub fn set_body_pose(
        &self,
        y: &mut [f64],
        body: BodyId,
        position_m: Vector3<f64>,
        orientation: UnitQuaternion<f64>,
    ) {
        if let Some(o) = self.body_state_offset(body) {
            let q = orientation.quaternion();
            y[o..o + 3].copy_from_slice(position_m.as_slice());
            y[o + 3..o + 7].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        }
    }

    /// Writes a body's velocity (ground axes, m/s) and angular velocity (body axes, rad/s).
    pub fn set_body_velocity(
        &self,
        y: &mut [f64],
        body: BodyId,
        velocity_m_per_s: Vector3<f64>,
        angular_velocity_body_rad_per_s: Vector3<f64>,
    ) {
        if let Some(o) = self.body_state_offset(body) {
            y[o + 7..o + 10].copy_from_slice(velocity_m_per_s.as_slice());
            y[o + 10..o + 13].copy_from_slice(angular_velocity_body_rad_per_s.as_slice());
        }
    }

    /// Kinematics of a marker in state `y`.
    pub fn marker_kinematics(&self, y: &[f64], marker: MarkerId) -> MarkerKinematics {
        let data = &self.markers[marker.index()];
        let body = match data.slot {
            0 => BodyKinematics::REST,
            slot => body_kinematics(y, slot - 1),
        };
        data.kinematics(&body)
    }

    /// Kinetic energy of all bodies, J.
    pub fn kinetic_energy_j(&self, y: &[f64]) -> f64 {
        self.bodies
            .iter()
            .enumerate()
            .map(|(k, body)| {
                let o = k * STATES_PER_BODY;
                let v = Vector3::new(y[o + 7], y[o + 8], y[o + 9]);
                let w = Vector3::new(y[o + 10], y[o + 11], y[o + 12]);
                0.5 * body.mass_kg * v.norm_squared() + 0.5 * w.dot(&(body.inertia * w))
            })
            .sum()
    }

    /// Gravitational potential energy `−Σ m g·r`, J (zero at the origin).
    pub fn gravity_potential_j(&self, y: &[f64]) -> f64 {
        self.bodies
            .iter()
            .enumerate()
            .map(|(k, body)| {
                let o = k * STATES_PER_BODY;
                -body.mass_kg * self.gravity_m_per_s2.dot(&Vector3::new(y[o], y[o + 1], y[o + 2]))
            })
            .sum()
    }

    /// Elastic potential energy stored in the built-in elements, J (user elements excluded).
    pub fn elastic_potential_j(&mut self, y: &[f64]) -> Result<f64, DynamicsError> {
        self.check_len(y)?;
        self.update_kinematics(y);
        Ok(self.builtins.iter().map(|e| e.potential(&self.markers, &self.kinematics)).sum())
    }

    /// Linear momentum (kg·m/s) and angular momentum about the ground origin (kg·m²/s), both
    /// in ground axes.
    pub fn momentum(&self, y: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let mut linear = Vector3::zeros();
        let mut angular = Vector3::zeros();
        for (k, body) in self.bodies.iter().enumerate() {
            let kin = body_kinematics(y, k);
            let p = body.mass_kg * kin.velocity_m_per_s;
            let o = k * STATES_PER_BODY;
            let w = Vector3::new(y[o + 10], y[o + 11], y[o + 12]);
            linear += p;
            angular += kin.position_m.cross(&p) + kin.rotation * (body.inertia * w);
        }
        (linear, angular)
    }

    /// Evaluates every element at `(time_s, y)` and writes its wrench to `out` (indexed by
    /// [`ElementId::index`]). Extra-state derivatives are discarded. For output sampling.
    pub fn element_wrenches_into(
        &mut self,
        time_s: f64,
        y: &[f64],
        out: &mut [Wrench],
    ) -> Result<(), DynamicsError> {
        self.check_len(y)?;
        if out.len() != self.elements.len() {
            return Err(DynamicsError::StateLength {
                expected: self.elements.len(),
                got: out.len(),
            });
        }
        self.update_kinematics(y);
        self.marker_scratch.clear();
        self.marker_scratch.resize(self.n_extra_states(), 0.0);
        let extra = &y[self.extra_state_offset()..];
        for (entry, wrench) in self.elements.iter().zip(out.iter_mut()) {
            *wrench = match entry.slot {
                ElementSlot::Builtin(k) => {
                    self.builtins[k].evaluate(&self.markers, &self.kinematics)
                }
                ElementSlot::User(k) => evaluate_user(
                    &self.users[k],
                    entry.markers,
                    &self.markers,
                    &self.kinematics,
                    time_s,
                    extra,
                    &mut self.marker_scratch,
                ),
            };
        }
        Ok(())
    }

    /// Net element load on every body (index 0 = ground reaction about the origin, index
    /// `k + 1` = free body `k` about its centre of mass); gravity excluded.
    pub fn body_loads_into(
        &mut self,
        time_s: f64,
        y: &[f64],
        out: &mut [BodyLoad],
    ) -> Result<(), DynamicsError> {
        self.check_len(y)?;
        if out.len() != self.bodies.len() + 1 {
            return Err(DynamicsError::StateLength {
                expected: self.bodies.len() + 1,
                got: out.len(),
            });
        }
        self.marker_scratch.clear();
        self.marker_scratch.resize(self.n_extra_states(), 0.0);
        let mut scratch = std::mem::take(&mut self.marker_scratch);
        self.update_kinematics(y);
        self.accumulate_loads(time_s, y, &mut scratch, false);
        self.marker_scratch = scratch;
        out.copy_from_slice(&self.loads);
        Ok(())
    }

    fn check_len(&self, y: &[f64]) -> Result<(), DynamicsError> {
        if y.len() != self.n_states() {
            return Err(DynamicsError::StateLength { expected: self.n_states(), got: y.len() });
        }
        Ok(())
    }

    #[inline]
    fn update_kinematics(&mut self, y: &[f64]) {
        for k in 0..self.bodies.len() {
            self.kinematics[k + 1] = body_kinematics(y, k);
        }
    }

    /// Sums element loads into `self.loads` (gravity added when `with_gravity`). Extra-state
    /// derivatives are added into `extra_dot` (zeroed by the caller).
    #[inline]
    fn accumulate_loads(
        &mut self,
        time_s: f64,
        y: &[f64],
        extra_dot: &mut [f64],
        with_gravity: bool,
    ) {
        let loads = &mut self.loads;
        loads[0] = BodyLoad::ZERO;
        for (k, body) in self.bodies.iter().enumerate() {
            loads[k + 1] = BodyLoad {
                force_n: if with_gravity {
                    body.mass_kg * self.gravity_m_per_s2
                } else {
                    Vector3::zeros()
                },
                moment_nm: Vector3::zeros(),
            };
        }
        let kin = &self.kinematics;
        let markers = &self.markers;
        for element in &self.builtins {
            let wrench = element.evaluate(markers, kin);
            apply_wrench(
                loads,
                kin,
                markers[element.markers[0]].slot,
                markers[element.markers[1]].slot,
                &wrench,
            );
        }
        let extra = &y[STATES_PER_BODY * self.bodies.len()..];
        for (user, &pair) in self.users.iter().zip(&self.user_markers) {
            let wrench = evaluate_user(user, pair, markers, kin, time_s, extra, extra_dot);
            apply_wrench(loads, kin, markers[pair[0]].slot, markers[pair[1]].slot, &wrench);
        }
    }
}

#[inline(always)]
fn evaluate_user<U: UserElement>(
    user: &U,
    pair: [usize; 2],
    markers: &[MarkerData],
    kin: &[BodyKinematics],
    time_s: f64,
    extra: &[f64],
    extra_dot: &mut [f64],
) -> Wrench {
    let (data_i, data_j) = (&markers[pair[0]], &markers[pair[1]]);
    let marker_i = data_i.kinematics(&kin[data_i.slot]);
    let marker_j = data_j.kinematics(&kin[data_j.slot]);
    let input =
        ElementInput { time_s, marker_i: &marker_i, marker_j: &marker_j, extra_states: extra };
    user.evaluate(&input, extra_dot)
}

#[inline(always)]
fn apply_wrench(
    loads: &mut [BodyLoad],
    kin: &[BodyKinematics],
    slot_i: usize,
    slot_j: usize,
    wrench: &Wrench,
) {
    let moment_j = wrench.moment_about(&kin[slot_j].position_m);
    let moment_i = wrench.moment_about(&kin[slot_i].position_m);
    loads[slot_j].force_n += wrench.force_n;
    loads[slot_j].moment_nm += moment_j;
    loads[slot_i].force_n -= wrench.force_n;
    loads[slot_i].moment_nm -= moment_i;
}

/// Kinematics of free body `k` from the state.
#[inline(always)]
pub(crate) fn body_kinematics(y: &[f64], k: usize) -> BodyKinematics {
    let b = &y[k * STATES_PER_BODY..(k + 1) * STATES_PER_BODY];
    let orientation = UnitQuaternion::new_normalize(Quaternion::new(b[3], b[4], b[5], b[6]));
    let rotation = orientation.to_rotation_matrix().into_inner();
    BodyKinematics {
        position_m: Vector3::new(b[0], b[1], b[2]),
        orientation,
        rotation,
        velocity_m_per_s: Vector3::new(b[7], b[8], b[9]),
        omega_world: rotation * Vector3::new(b[10], b[11], b[12]),
    }
}

impl<U: UserElement> OdeSystem for MultibodySystem<U> {
    fn n_states(&self) -> usize {
        STATES_PER_BODY * self.bodies.len() + self.extra_initial.len()
    }

    fn rhs(&mut self, time_s: f64, y: &[f64], dydt: &mut [f64]) {
        let n_body_states = STATES_PER_BODY * self.bodies.len();
        self.update_kinematics(y);
        let (body_dot, extra_dot) = dydt.split_at_mut(n_body_states);
        extra_dot.fill(0.0);
        self.accumulate_loads(time_s, y, extra_dot, true);
        for (k, body) in self.bodies.iter().enumerate() {
            let o = k * STATES_PER_BODY;
            let b = &y[o..o + STATES_PER_BODY];
            let d = &mut body_dot[o..o + STATES_PER_BODY];
            let kin = &self.kinematics[k + 1];
            let load = &self.loads[k + 1];
            let omega = Vector3::new(b[10], b[11], b[12]);
            // ṙ = v
            d[BodyState::POSITION..BodyState::POSITION + 3].copy_from_slice(&b[7..10]);
            // q̇ = ½ q ⊗ (0, ω) with the raw (unnormalised) q, which keeps |q| constant exactly.
            let (qw, qv) = (b[3], Vector3::new(b[4], b[5], b[6]));
            let qv_dot = 0.5 * (qw * omega + qv.cross(&omega));
            d[3] = -0.5 * qv.dot(&omega);
            d[4] = qv_dot.x;
            d[5] = qv_dot.y;
            d[6] = qv_dot.z;
            // m v̇ = F
            let acceleration = load.force_n / body.mass_kg;
            d[7] = acceleration.x;
            d[8] = acceleration.y;
            d[9] = acceleration.z;
            // J ω̇ = τ − ω × Jω (Euler, body axes)
            let torque = kin.rotation.tr_mul(&load.moment_nm);
            let alpha = body.inverse_inertia * (torque - omega.cross(&(body.inertia * omega)));
            d[10] = alpha.x;
            d[11] = alpha.y;
            d[12] = alpha.z;
        }
    }

    fn check_state(&self, _time_s: f64, y: &[f64]) -> StateCheck {
        let limits = &self.limits;
        let exceeded = |quantity, value: f64, limit: f64| {
            (value.is_nan() || value > limit).then_some(StateCheck::Diverged {
                quantity,
                value,
                limit,
            })
        };
        for k in 0..self.bodies.len() {
            let o = k * STATES_PER_BODY;
            let b = &y[o..o + STATES_PER_BODY];
            let r = &self.reference_state[o..o + STATES_PER_BODY];
            if limits.max_displacement_m.is_finite() {
                let value = Vector3::new(b[0] - r[0], b[1] - r[1], b[2] - r[2]).norm();
                if let Some(c) = exceeded("body displacement", value, limits.max_displacement_m) {
                    return c;
                }
            }
            if limits.max_speed_m_per_s.is_finite() {
                let value = Vector3::new(b[7], b[8], b[9]).norm();
                if let Some(c) = exceeded("body speed", value, limits.max_speed_m_per_s) {
                    return c;
                }
            }
            if limits.max_angular_speed_rad_per_s.is_finite() {
                let value = Vector3::new(b[10], b[11], b[12]).norm();
                if let Some(c) =
                    exceeded("body angular speed", value, limits.max_angular_speed_rad_per_s)
                {
                    return c;
                }
            }
            if limits.max_rotation_rad.is_finite() {
                // Rotation angle φ of q_ref⁻¹q: cos(φ/2) = |q_ref·q| / (|q_ref||q|). Compare the
                // cosines (no acos on the hot path) and compute the angle only when exceeded.
                let dot = r[3] * b[3] + r[4] * b[4] + r[5] * b[5] + r[6] * b[6];
                let norms = (r[3] * r[3] + r[4] * r[4] + r[5] * r[5] + r[6] * r[6]).sqrt()
                    * (b[3] * b[3] + b[4] * b[4] + b[5] * b[5] + b[6] * b[6]).sqrt();
                let cos_half = (dot.abs() / norms).min(1.0);
                let limit = limits.max_rotation_rad;
                if cos_half.is_nan()
                    || (limit < std::f64::consts::PI && cos_half < (0.5 * limit).cos())
                {
                    let value = 2.0 * cos_half.acos();
                    return StateCheck::Diverged { quantity: "body rotation", value, limit };
                }
            }
        }
        StateCheck::Ok
    }
}
