//! Rigid multibody engine: bodies, markers, force elements, integrators, static equilibrium and
//! modal analysis.
//!
//! The engine knows nothing about monorails; the `monorail-vehicle` crate builds the SAFEGE car
//! on top of it.
//! All quantities are SI (m, kg, s, N, rad).
//!
//! # The multibody core
//! - **Bodies** ([`BodyParams`]) are free rigid bodies with 6 DOF. The body frame's origin is
//!   the centre of mass. Orientation is a unit quaternion, which has no singularity anywhere, so
//!   a body may tumble through any angle. Linear velocity is in ground axes and angular velocity
//!   in body axes. The equations are the full nonlinear Newton–Euler equations, including the
//!   gyroscopic term `ω × Jω`, and gravity ([`SystemBuilder::set_gravity`], default −9.80665 m/s²
//!   along z).
//! - **The ground** (guideway) is [`BodyId::GROUND`]. It is fixed and can carry markers.
//! - **Markers** ([`MarkerParams`], [`SystemBuilder::add_marker_at`]) are named points with
//!   frames, fixed on a body or on the ground. Force elements act between two markers.
//! - **Force elements**: [`BushingParams`] (6-axis, with preload), [`AirSpringParams`]
//!   (3 directions), [`SpringDamperParams`] (point to point), [`TractionRodParams`] (axial, along
//!   the current rod line) and [`BumpStopParams`] (gap + stiffness). Each stiffness is a
//!   [`Characteristic`]: linear, or a [`PiecewiseLinear`] force–displacement table.
//!   Deflections are measured in the frame of marker `i`. The sign convention (load on `j`, the
//!   exact opposite on `i` at the same point) makes action = reaction hold by construction.
//!   Every undamped characteristic has a potential (see the `elements` module docs), so
//!   energy is conserved.
//! - **User elements** ([`UserElement`]) are the extension point, and the vehicle's tyre contact
//!   is one. A user element reads the time, the kinematics of both its markers (position,
//!   orientation, velocity and angular velocity, all in ground axes) and all extra states. It
//!   returns a [`Wrench`] and may add to the derivatives of extra states.
//! - **Extra first-order states** ([`SystemBuilder::add_extra_states`]), such as wheel spins,
//!   are appended after the body states. Their derivatives start at zero on every right-hand
//!   side, and user elements add to them.
//! - **State** is one contiguous `&[f64]`. Free body `k` occupies 13 entries at `13·k` (offsets in
//!   [`BodyState`]), and the extra states follow at [`MultibodySystem::extra_state_offset`].
//!   [`MultibodySystem`] implements [`OdeSystem`], whose `rhs` allocates nothing, and
//!   [`OdeSystem::check_state`], which applies the [`DivergenceLimits`].
//! - **Analyses** work in minimal coordinates: 6 pose coordinates per body (a rotation vector
//!   in body axes replaces the quaternion), 6 velocities, then the extra states ([`Dof`],
//!   [`MinimalLinearisation`]). [`MultibodySystem::static_equilibrium`] runs Newton on the
//!   accelerations with a faer LU ([`EquilibriumConfig`]; an undetermined coordinate is named,
//!   and can be held with `fixed_dofs`). [`MultibodySystem::modal_analysis`] reports each mode's
//!   natural frequency, damping ratio and dominant body coordinate ([`ModalReport`]).
//!   [`MultibodySystem::explicit_step_bound`] estimates the fastest eigenvalue from the element
//!   stiffnesses; pass it to [`rk4_stable_step_s`] to get the RK4 step.
//!
//! A typical run builds the system, settles it with `static_equilibrium`, calls
//! `set_reference_state` with the equilibrium and sets the divergence limits, then integrates
//! with [`integrate`]. A system without user elements is a `SystemBuilder<NoUserElement>`
//! (write `let mut builder: SystemBuilder = SystemBuilder::new();`).
//!
//! # Example: a wheel on the ground with a spin state (a custom element)
//! ```
//! use monorail_dynamics::{
//!     BodyId, BodyParams, ElementInput, ExtraStates, MarkerId, MultibodySystem, OdeSystem,
//!     SpringDamperParams, SystemBuilder, UserElement, Wrench,
//! };
//! use nalgebra::{UnitQuaternion, Vector3};
//!
//! /// A toy contact: vertical spring under the hub, and a spin state driven by a constant
//! /// torque against a viscous bearing. (The real tyre element lives in the `monorail-vehicle` crate.)
//! struct ToyContact {
//!     hub: MarkerId,
//!     ground: MarkerId,
//!     spin: ExtraStates,
//!     stiffness_n_per_m: f64,
//! }
//!
//! impl UserElement for ToyContact {
//!     fn markers(&self) -> [MarkerId; 2] {
//!         [self.ground, self.hub] // the wrench acts on the hub (marker j)
//!     }
//!     fn evaluate(&self, input: &ElementInput<'_>, extra_dot: &mut [f64]) -> Wrench {
//!         let hub = input.marker_j;
//!         let deflection_m = (0.5 - hub.position_m.z).max(0.0); // 0.5 m wheel radius
//!         let spin_rad_per_s = input.extra_states[self.spin.index(0)];
//!         // Spin acceleration of a 1 kg·m² wheel: 10 N·m drive minus 1 N·m·s/rad bearing.
//!         extra_dot[self.spin.index(0)] += 10.0 - 1.0 * spin_rad_per_s;
//!         Wrench {
//!             force_n: Vector3::new(0.0, 0.0, self.stiffness_n_per_m * deflection_m),
//!             moment_nm: Vector3::zeros(),
//!             point_m: hub.position_m - 0.5 * Vector3::z(), // the contact point
//!         }
//!     }
//! }
//!
//! let mut builder = SystemBuilder::<ToyContact>::new();
//! let axle = builder.add_body(BodyParams::new("axle", 100.0, [5.0, 4.0, 5.0], Vector3::new(0.0, 0.0, 0.49)))?;
//! let hub = builder.add_marker_at(axle, "hub", Vector3::new(0.0, 0.0, 0.49), UnitQuaternion::identity())?;
//! let ground = builder.add_marker_at(BodyId::GROUND, "road", Vector3::zeros(), UnitQuaternion::identity())?;
//! let anchor = builder.add_marker_at(BodyId::GROUND, "anchor", Vector3::new(-2.0, 0.0, 0.49), UnitQuaternion::identity())?;
//! // A built-in element: a longitudinal spring–damper holding the axle in place.
//! builder.add_spring_damper("tether", anchor, hub, SpringDamperParams {
//!     free_length_m: 2.0,
//!     stiffness_n_per_m: 1.0e4.into(),
//!     damping_n_s_per_m: 100.0,
//!     preload_n: 0.0,
//! })?;
//! let spin = builder.add_extra_states(&[0.0]);
//! builder.add_user_element("contact", ToyContact { hub, ground, spin, stiffness_n_per_m: 1.0e5 })?;
//! let mut system: MultibodySystem<ToyContact> = builder.build()?;
//!
//! let y = system.initial_state();
//! let mut dydt = vec![0.0; system.n_states()];
//! system.rhs(0.0, &y, &mut dydt);
//! // 1 cm deflection at 1e5 N/m = 1000 N up, minus 981 N of weight: the axle accelerates up.
//! let vertical_acceleration = dydt[7 + 2];
//! assert!((vertical_acceleration - (1000.0 - 100.0 * 9.80665) / 100.0).abs() < 1e-9);
//! assert_eq!(dydt[system.extra_state_offset()], 10.0); // spin acceleration at rest
//! # Ok::<(), monorail_dynamics::DynamicsError>(())
//! ```

mod body;
mod describe;
mod element;
mod elements;
mod equilibrium;
mod error;
mod integrate;
mod linearise;
mod minimal;
mod modal;
mod ode;
mod step_bound;
mod system;
mod table;

pub use crate::{
    body::{
        BodyId, BodyParams, BodyState, ExtraStates, MarkerId, MarkerKinematics, MarkerParams,
        STATES_PER_BODY,
    },
    describe::MarkerDescription,
    element::{ElementInput, ElementStiffness, NoUserElement, UserElement, Wrench},
    elements::{
        AirSpringParams, BumpStopParams, BushingParams, ElementLaw, SpringDamperParams,
        TractionRodParams,
    },
    equilibrium::{EquilibriumConfig, EquilibriumReport},
    error::DynamicsError,
    integrate::{
        AnyIntegrator, Dopri5, Dopri5Config, IntegrateConfig, IntegrateReport, Integrator,
        IntegratorConfig, RK4_STABILITY_RADIUS, Rk4, Rk4Config, Sink, Stats, TrBdf2, TrBdf2Config,
        integrate, oscillator_max_eigenvalue_rad_per_s, rk4_stable_step_s,
    },
    linearise::{FdJacobian, FdScheme, Mode, ModeKind, jacobian_fd, modes_of},
    minimal::{Dof, MinimalLinearisation},
    modal::{BodyMode, ModalReport, ModeDof},
    ode::{OdeSystem, StateCheck},
    step_bound::StepBoundReport,
    system::{
        BodyLoad, DivergenceLimits, ElementId, MultibodySystem, STANDARD_GRAVITY_M_PER_S2,
        SystemBuilder,
    },
    table::{Characteristic, PiecewiseLinear},
};
