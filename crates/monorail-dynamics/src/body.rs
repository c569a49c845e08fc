//! Rigid bodies, markers and the layout of their states in the state vector.
//!
//! Orientation is a unit quaternion (scalar first in the state), singularity-free; the
//! quaternion is re-normalised whenever it is read, so integrator drift of its norm never
//! distorts the rotation. Linear velocity is in the ground frame, angular velocity in the body
//! frame (Euler's equations are then constant-coefficient).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::DynamicsError;

/// Identifies a body of a [`crate::MultibodySystem`]; [`BodyId::GROUND`] is the fixed ground
/// (guideway) frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BodyId(pub(crate) u32);

impl BodyId {
    /// The ground (guideway): fixed, infinitely massive, frame = ground frame.
    pub const GROUND: BodyId = BodyId(0);

    /// Index among the free bodies (0-based, the order of addition), `None` for the ground.
    pub fn free_index(self) -> Option<usize> {
        (self.0 as usize).checked_sub(1)
    }

    /// The id of the `free_idx`-th free body (0-based, order of addition).
    pub fn from_free_index(free_idx: usize) -> BodyId {
        BodyId(u32::try_from(free_idx + 1).expect("invariant: fewer than 2^32 bodies"))
    }

    /// Whether this is the ground.
    pub fn is_ground(self) -> bool {
        self.0 == 0
    }
}

/// Identifies a marker (a point with a frame fixed on a body or on the ground).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MarkerId(pub(crate) u32);

impl MarkerId {
    /// Index of the marker in order of addition.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Physical description of one rigid body. The body frame has its origin at the centre of mass.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyParams {
    /// Unique name (used in errors and reports).
    pub name: String,
    /// Mass, kg (> 0).
    pub mass_kg: f64,
    /// Inertia tensor about the centre of mass in body axes, kg·m² (symmetric positive definite).
    pub inertia_kg_m2: Matrix3<f64>,
    /// Nominal (initial) position of the centre of mass in the ground frame, m.
    pub position_m: Vector3<f64>,
    /// Nominal (initial) orientation: rotates body axes into ground axes.
    pub orientation: UnitQuaternion<f64>,
}

impl BodyParams {
    /// A body with a diagonal inertia tensor `[ixx, iyy, izz]` (kg·m²) at `position_m`, axes
    /// aligned with the ground.
    pub fn new(
        name: &str,
        mass_kg: f64,
        principal_inertia_kg_m2: [f64; 3],
        position_m: Vector3<f64>,
    ) -> BodyParams {
        BodyParams {
            name: name.to_owned(),
            mass_kg,
            inertia_kg_m2: Matrix3::from_diagonal(&Vector3::from(principal_inertia_kg_m2)),
            position_m,
            orientation: UnitQuaternion::identity(),
        }
    }

    pub(crate) fn validate(&self) -> Result<(), DynamicsError> {
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return Err(DynamicsError::NonPositiveMass {
                body: self.name.clone(),
                mass_kg: self.mass_kg,
            });
        }
        let invalid =
            |reason| Err(DynamicsError::InvalidInertia { body: self.name.clone(), reason });
        let inertia = &self.inertia_kg_m2;
        if inertia.iter().any(|v| !v.is_finite()) {
            return invalid("not finite");
        }
        let scale = inertia.abs().max();
        if (inertia - inertia.transpose()).abs().max() > 1e-12 * scale {
            return invalid("not symmetric");
        }
        let principal = inertia.symmetric_eigenvalues();
        if principal.iter().any(|&p| p <= 0.0) {
            return invalid("not positive definite");
        }
        let sum = principal.sum();
        // Each principal moment must not exceed the sum of the other two (a real mass
        // distribution); a relative slack of 1e-9 admits thin rods and plates given exactly.
        if principal.iter().any(|&p| 2.0 * p > sum * (1.0 + 1e-9)) {
            return invalid("violates the triangle inequality");
        }
        for (field, value) in [
            ("position_m", self.position_m.norm()),
            ("orientation", self.orientation.coords.norm()),
        ] {
            if !value.is_finite() {
                return Err(DynamicsError::NonFiniteParameter {
                    item: self.name.clone(),
                    field,
                    value,
                });
            }
        }
        Ok(())
    }
}

/// Where a marker sits on its body.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerParams {
    /// Unique name.
    pub name: String,
    /// The body (or [`BodyId::GROUND`]) the marker is fixed to.
    pub body: BodyId,
    /// Position relative to the body's centre of mass, in body axes, m (for the ground: in the
    /// ground frame).
    pub position_m: Vector3<f64>,
    /// Orientation of the marker frame relative to the body frame.
    pub orientation: UnitQuaternion<f64>,
}

/// Position, orientation and velocities of a marker, all in the ground frame.
///
/// This is what force elements see; it is computed from the state on every right-hand side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerKinematics {
    /// Position of the marker origin, m.
    pub position_m: Vector3<f64>,
    /// Rotation matrix whose columns are the marker's x, y, z axes in ground coordinates.
    pub rotation: Matrix3<f64>,
    /// Velocity of the marker origin, m/s.
    pub velocity_m_per_s: Vector3<f64>,
    /// Angular velocity of the marker frame (= of its body), rad/s.
    pub angular_velocity_rad_per_s: Vector3<f64>,
}

/// Number of states per free body: position (3), quaternion (4), velocity (3), angular
/// velocity (3).
pub const STATES_PER_BODY: usize = 13;

/// Offsets of a body's states inside its block of [`STATES_PER_BODY`] entries.
///
/// Block of body `k` (0-based free index) starts at `k * STATES_PER_BODY`; the extra
/// first-order states follow all body blocks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyState {}

impl BodyState {
    /// Centre-of-mass position in the ground frame, m (3 entries).
    pub const POSITION: usize = 0;
    /// Orientation quaternion `(w, x, y, z)`, rotating body axes into ground axes (4 entries).
    pub const QUATERNION: usize = 3;
    /// Centre-of-mass velocity in the ground frame, m/s (3 entries).
    pub const VELOCITY: usize = 7;
    /// Angular velocity in body axes, rad/s (3 entries).
    pub const ANGULAR_VELOCITY: usize = 10;
}

/// A contiguous range of extra first-order states, handed out by
/// [`crate::SystemBuilder::add_extra_states`].
///
/// Indices are relative to the start of the extra-state block, i.e. they index the
/// `extra_states` slice of [`crate::ElementInput`] and the derivative slice of
/// [`crate::UserElement::evaluate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExtraStates {
    /// First index in the extra-state block.
    pub start: usize,
    /// Number of states.
    pub len: usize,
}

impl ExtraStates {
    /// The index (in the extra block) of the `k`-th state of this range.
    pub fn index(self, k: usize) -> usize {
        debug_assert!(k < self.len, "extra state {k} outside a range of {}", self.len);
        self.start + k
    }

    /// The range as `start..start + len`.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start..self.start + self.len
    }
}

/// Per-body data the right-hand side needs, precomputed at build time.
#[derive(Debug, Clone)]
pub(crate) struct BodyData {
    pub(crate) name: String,
    pub(crate) mass_kg: f64,
    pub(crate) inertia: Matrix3<f64>,
    pub(crate) inverse_inertia: Matrix3<f64>,
    pub(crate) nominal_position_m: Vector3<f64>,
    pub(crate) nominal_orientation: UnitQuaternion<f64>,
}

/// Per-marker data, precomputed at build time.
#[derive(Debug, Clone)]
pub(crate) struct MarkerData {
    pub(crate) name: String,
    /// Kinematics slot: 0 = ground, k + 1 = free body k.
    pub(crate) slot: usize,
    pub(crate) local_position_m: Vector3<f64>,
    pub(crate) local_rotation: Matrix3<f64>,
    pub(crate) local_orientation: UnitQuaternion<f64>,
    /// Whether the local orientation is the identity (skips a matrix product per use).
    pub(crate) aligned: bool,
}

/// Kinematics of one body (or the ground) evaluated from the state; scratch of the rhs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyKinematics {
    pub(crate) position_m: Vector3<f64>,
    pub(crate) orientation: UnitQuaternion<f64>,
    pub(crate) rotation: Matrix3<f64>,
    pub(crate) velocity_m_per_s: Vector3<f64>,
    /// Angular velocity in ground axes.
    pub(crate) omega_world: Vector3<f64>,
}

impl BodyKinematics {
    pub(crate) const REST: BodyKinematics = BodyKinematics {
        position_m: Vector3::new(0.0, 0.0, 0.0),
        orientation: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)),
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        velocity_m_per_s: Vector3::new(0.0, 0.0, 0.0),
        omega_world: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// Point kinematics of a marker: position and velocity only (cheaper than a full frame).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PointKinematics {
    pub(crate) position_m: Vector3<f64>,
    pub(crate) velocity_m_per_s: Vector3<f64>,
}

/// Frame kinematics of a marker used by the built-in elements.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FrameKinematics {
    pub(crate) position_m: Vector3<f64>,
    pub(crate) velocity_m_per_s: Vector3<f64>,
    pub(crate) rotation: Matrix3<f64>,
    pub(crate) orientation: UnitQuaternion<f64>,
    pub(crate) omega_world: Vector3<f64>,
}

impl MarkerData {
    #[inline(always)]
    pub(crate) fn point(&self, body: &BodyKinematics) -> PointKinematics {
        let arm = body.rotation * self.local_position_m;
        PointKinematics {
            position_m: body.position_m + arm,
            velocity_m_per_s: body.velocity_m_per_s + body.omega_world.cross(&arm),
        }
    }

    #[inline(always)]
    pub(crate) fn frame(&self, body: &BodyKinematics) -> FrameKinematics {
        let arm = body.rotation * self.local_position_m;
        let (rotation, orientation) = if self.aligned {
            (body.rotation, body.orientation)
        } else {
            (body.rotation * self.local_rotation, body.orientation * self.local_orientation)
        };
        FrameKinematics {
            position_m: body.position_m + arm,
            velocity_m_per_s: body.velocity_m_per_s + body.omega_world.cross(&arm),
            rotation,
            orientation,
            omega_world: body.omega_world,
        }
    }

    #[inline(always)]
    pub(crate) fn kinematics(&self, body: &BodyKinematics) -> MarkerKinematics {
        let frame = self.frame(body);
        MarkerKinematics {
            position_m: frame.position_m,
            rotation: frame.rotation,
            velocity_m_per_s: frame.velocity_m_per_s,
            angular_velocity_rad_per_s: frame.omega_world,
        }
    }
}
