//! The force-element extension point: [`UserElement`] and the data it exchanges with the system.
//!
//! # Sign convention (action = reaction by construction)
//! Every element acts between two markers, `i` (base) and `j` (action). It returns one
//! [`Wrench`]: a force and a moment, in ground axes, acting on the body of marker `j` with the
//! force applied at the point [`Wrench::point_m`]. The body of marker `i` receives exactly the
//! opposite force at the *same* point and the opposite moment. Forces and moments about any
//! common point therefore sum to zero for every element, whatever it computes.

use nalgebra::Vector3;

use crate::{MarkerId, MarkerKinematics};

/// A force and a moment (ground axes) acting on the body of marker `j`; the body of marker `i`
/// gets the negatives at the same point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Force on the body of marker `j`, N, ground axes.
    pub force_n: Vector3<f64>,
    /// Pure moment (couple) on the body of marker `j`, N·m, ground axes.
    pub moment_nm: Vector3<f64>,
    /// Point of application of the force, m, ground frame (for both bodies).
    pub point_m: Vector3<f64>,
}

impl Wrench {
    /// No load.
    pub const ZERO: Wrench = Wrench {
        force_n: Vector3::new(0.0, 0.0, 0.0),
        moment_nm: Vector3::new(0.0, 0.0, 0.0),
        point_m: Vector3::new(0.0, 0.0, 0.0),
    };

    /// The moment of this wrench on body `j` about `reference_m` (ground frame), N·m.
    pub fn moment_about(&self, reference_m: &Vector3<f64>) -> Vector3<f64> {
        (self.point_m - reference_m).cross(&self.force_n) + self.moment_nm
    }
}

/// What a [`UserElement`] sees at one evaluation of the right-hand side.
#[derive(Debug, Clone, Copy)]
pub struct ElementInput<'a> {
    /// Simulation time, s.
    pub time_s: f64,
    /// Kinematics of the base marker `i`, ground frame.
    pub marker_i: &'a MarkerKinematics,
    /// Kinematics of the action marker `j`, ground frame.
    pub marker_j: &'a MarkerKinematics,
    /// All extra first-order states of the system (index with an [`crate::ExtraStates`]).
    pub extra_states: &'a [f64],
}

/// Stiffness and damping an element can exert, used only to bound the explicit step size
/// ([`crate::MultibodySystem::explicit_step_bound`]). Give the largest tangent values over the
/// expected operating range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementStiffness {
    /// Largest translational stiffness along any axis, N/m.
    pub translational_n_per_m: f64,
    /// Largest rotational stiffness about any axis, N·m/rad.
    pub rotational_nm_per_rad: f64,
    /// Largest translational damping, N·s/m.
    pub translational_damping_n_s_per_m: f64,
    /// Largest rotational damping, N·m·s/rad.
    pub rotational_damping_nm_s_per_rad: f64,
}

impl ElementStiffness {
    /// An element without stiffness or damping.
    pub const ZERO: ElementStiffness = ElementStiffness {
        translational_n_per_m: 0.0,
        rotational_nm_per_rad: 0.0,
        translational_damping_n_s_per_m: 0.0,
        rotational_damping_nm_s_per_rad: 0.0,
    };
}

/// A force element supplied by the user (or by the vehicle crate: the tyre contact).
///
/// The system evaluates it once per right-hand side, after all built-in elements. It must be a
/// pure function of its input (adaptive and implicit integrators evaluate trial states) and
/// must not allocate. It may *add* to the derivatives of extra states (which start at zero on
/// every right-hand side, so several elements can contribute to one state), typically of the
/// states it registered with [`crate::SystemBuilder::add_extra_states`].
///
/// Use [`NoUserElement`] when a system has no user elements; use an enum of your element kinds
/// for static dispatch, or `Box<dyn UserElement + Send + Sync>` for open sets.
pub trait UserElement {
    /// The two markers `[i, j]` the element acts between; the returned [`Wrench`] acts on the
    /// body of `j` and its negative on the body of `i` (see the module docs).
    fn markers(&self) -> [MarkerId; 2];

    /// Computes the load at one instant and adds to `extra_state_derivatives` (the
    /// time-derivatives of all extra states; same indexing as `input.extra_states`).
    fn evaluate(&self, input: &ElementInput<'_>, extra_state_derivatives: &mut [f64]) -> Wrench;

    /// Stiffness and damping for the explicit step bound; the default claims none.
    fn stiffness(&self) -> ElementStiffness {
        ElementStiffness::ZERO
    }
}

impl<T: UserElement + ?Sized> UserElement for Box<T> {
    fn markers(&self) -> [MarkerId; 2] {
        (**self).markers()
    }

    fn evaluate(&self, input: &ElementInput<'_>, extra_state_derivatives: &mut [f64]) -> Wrench {
        (**self).evaluate(input, extra_state_derivatives)
    }

    fn stiffness(&self) -> ElementStiffness {
        (**self).stiffness()
    }
}

/// The user-element type of a system that has none (uninhabited).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoUserElement {}

impl UserElement for NoUserElement {
    fn markers(&self) -> [MarkerId; 2] {
        match *self {}
    }

    fn evaluate(&self, _input: &ElementInput<'_>, _extra: &mut [f64]) -> Wrench {
        match *self {}
    }
}
