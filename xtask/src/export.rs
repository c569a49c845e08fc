//! `cargo xtask export`: the assembled vehicle at static equilibrium as a neutral JSON file
//! (`model.json` in `--out`), for building the same car in another multibody code
//! (docs/validation.md describes the schema; `validation/exudyn/` reads it).
//!
//! The file holds every body (mass, inertia about its centre of mass in body axes, pose at
//! equilibrium), every force element (type, bodies, marker frames in body axes, its law's
//! parameters, the force law in words, the point where the force acts, whether it is active
//! and its load at equilibrium), every tyre contact linearised at equilibrium (the exact
//! Jacobian of its load, and per contact axis the stiffness and damping it implies), and our
//! modal results (car-body modes of the Fiala model and of the linear-tyre model, and every
//! mode of the latter).

use std::path::PathBuf;

use monorail_dynamics::{BodyId, Characteristic, ElementLaw, ModeDof, Wrench};
use monorail_vehicle::{
    ContactSurface, LinearContact, RailProfile, VehicleDescription, VehicleModal, VehicleModel,
};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::{output::write_atomic, pipeline::input, pipeline::progress::Progress};

/// Version tag of the file's layout.
pub(crate) const SCHEMA: &str = "monorail-export/2";

/// Flags of `cargo xtask export`.
#[derive(Debug, clap::Args)]
pub(crate) struct ExportArgs {
    /// Vehicle description (TOML) [default: the embedded default vehicle].
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// Passenger load case AW0, AW1, AW2 or AW3 [default: the file's payload.load_case].
    #[arg(long, value_name = "CASE")]
    load_case: Option<monorail_vehicle::LoadCase>,
    /// Output directory (the file is `model.json` in it).
    #[arg(long, value_name = "DIR", default_value = "out/export")]
    out: PathBuf,
    /// Only warnings on stderr.
    #[arg(long)]
    quiet: bool,
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ModelExport {
    /// [`SCHEMA`].
    pub(crate) schema: String,
    /// Where the description came from.
    pub(crate) source: String,
    /// Passenger load case.
    pub(crate) load_case: String,
    /// Running speed V, m/s (the frame of the model moves at V along +x; the guideway
    /// material moves at −V in it).
    pub(crate) speed_m_per_s: f64,
    /// Gravity, m/s², ground axes.
    pub(crate) gravity_m_per_s2: [f64; 3],
    /// Sum of the body masses, kg.
    pub(crate) total_mass_kg: f64,
    /// The static equilibrium.
    pub(crate) equilibrium: EquilibriumExport,
    /// The free bodies, in the order of the model's state.
    pub(crate) bodies: Vec<BodyExport>,
    /// The built-in force elements (the tyres are in `tyres`).
    pub(crate) elements: Vec<ElementExport>,
    /// The tyre contacts linearised at equilibrium.
    pub(crate) tyres: Vec<TyreExport>,
    /// Our modal results.
    pub(crate) modes: ModesExport,
    /// Our free response of the linear-tyre model to a velocity kick of the car body.
    pub(crate) response: ResponseExport,
    /// Our responses to a prescribed profile on one rail (linear tyres, and the Fiala model).
    pub(crate) rail_responses: Vec<RailResponseExport>,
}

/// The prescribed profile of a rail-excited response, in closed form along the track
/// coordinate x (m); a surface displacement along +z (running surfaces) or +y (side walls).
/// A wheel whose centre is at moving-frame x_c at equilibrium sees it at x = V·t + x_c.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub(crate) enum ProfileExport {
    /// u = H/2 (1 − cos(2π s/L)), s = x − start, for 0 ≤ s ≤ L; else 0.
    Bump {
        /// Start, m.
        start_m: f64,
        /// Length L, m.
        length_m: f64,
        /// Height H, m.
        height_m: f64,
    },
    /// u = A sin(2π(k0 s + (k1 − k0) s²/(2L))), s = x − start, for 0 ≤ s ≤ L; else 0.
    SweptSine {
        /// Start, m.
        start_m: f64,
        /// Sweep length L, m.
        length_m: f64,
        /// Amplitude A, m.
        amplitude_m: f64,
        /// k0, 1/m.
        start_wavenumber_per_m: f64,
        /// k1, 1/m.
        end_wavenumber_per_m: f64,
    },
}

/// A response to a prescribed profile on one rail from the equilibrium at rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct RailResponseExport {
    /// Name of the case.
    pub(crate) name: String,
    /// The surface that carries the profile (`left_running`, `right_running`, `left_wall`,
    /// `right_wall`; the tyres' `surface`).
    pub(crate) surface: String,
    /// The profile.
    pub(crate) profile: ProfileExport,
    /// Integrator (classical RK4 at a fixed step).
    pub(crate) integrator: String,
    /// Its step, s.
    pub(crate) step_s: f64,
    /// The bodies recorded, in the order of each row's blocks of 6.
    pub(crate) bodies: Vec<String>,
    /// Output times, s.
    pub(crate) time_s: Vec<f64>,
    /// Linear tyres: per output, per recorded body, the centre-of-mass displacement from
    /// equilibrium (m, ground axes) and the rotation vector of R·R₀ᵀ (rad, ground axes).
    pub(crate) linear_tyres: Vec<Vec<f64>>,
    /// The same with the Fiala contacts (irregularity off; from the Fiala equilibrium).
    pub(crate) fiala: Vec<Vec<f64>>,
}

/// The bodies recorded in the rail-excited responses.
const RAIL_RESPONSE_BODIES: [&str; 3] = ["car_body", "front.frame", "rear.frame"];
/// Where the profiles start: this far ahead of the leading wheel centre, m.
const PROFILE_LEAD_M: f64 = 1.0;
/// The bump: height, m, and length, m (1 − cos, on the left running surface).
const BUMP_HEIGHT_M: f64 = 0.01;
/// The bump's length, m.
const BUMP_LENGTH_M: f64 = 2.0;
/// The swept sine on the left side wall: amplitude, m.
const SWEEP_AMPLITUDE_M: f64 = 0.002;
/// The sweep's start and end frequency at the running speed, Hz (over the response's
/// duration for the leading wheel).
const SWEEP_FREQUENCIES_HZ: [f64; 2] = [0.5, 10.0];

/// A free response of the linear-tyre model from the equilibrium with the car body's velocity
/// kicked: a deterministic transient that excites every car-body mode, for a time-domain
/// comparison with the same equations in another code.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ResponseExport {
    /// Initial velocity of the car body's centre of mass, ground axes, m/s.
    pub(crate) car_body_velocity_m_per_s: [f64; 3],
    /// Initial angular velocity of the car body, ground axes, rad/s.
    pub(crate) car_body_angular_velocity_rad_per_s: [f64; 3],
    /// Integrator (classical RK4 at a fixed step).
    pub(crate) integrator: String,
    /// Its step, s.
    pub(crate) step_s: f64,
    /// Output times, s.
    pub(crate) time_s: Vec<f64>,
    /// The car body at each output: centre-of-mass displacement from equilibrium (m, ground
    /// axes) and rotation vector of R·R₀ᵀ (rad, ground axes).
    pub(crate) car_body: Vec<[f64; 6]>,
    /// Wall time of the integration, s (the file's only field that depends on the machine).
    pub(crate) wall_time_s: f64,
}

/// The car body's velocity kick of the free response (m/s, ground axes).
const KICK_VELOCITY_M_PER_S: [f64; 3] = [0.02, 0.05, 0.05];
/// The car body's angular-velocity kick of the free response (rad/s, ground axes).
const KICK_ANGULAR_VELOCITY_RAD_PER_S: [f64; 3] = [0.02, 0.01, 0.01];
/// Duration of the free response, s (a few periods of the slowest car-body mode but surge).
const RESPONSE_DURATION_S: f64 = 4.0;
/// Output interval of the free response, s.
const RESPONSE_OUTPUT_S: f64 = 0.01;

/// The equilibrium's residuals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct EquilibriumExport {
    /// Newton iterations.
    pub(crate) iterations: usize,
    /// Largest net force on a body, N.
    pub(crate) max_force_residual_n: f64,
    /// Largest net moment on a body, N·m.
    pub(crate) max_moment_residual_n_m: f64,
    /// Vehicle weight, N.
    pub(crate) weight_n: f64,
}

/// One rigid body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct BodyExport {
    /// Name, e.g. `front.frame`.
    pub(crate) name: String,
    /// Mass, kg.
    pub(crate) mass_kg: f64,
    /// Inertia tensor about the centre of mass, body axes, kg·m² (row-major).
    pub(crate) inertia_kg_m2: [[f64; 3]; 3],
    /// Centre of mass at equilibrium, m (moving frame).
    pub(crate) position_m: [f64; 3],
    /// Orientation at equilibrium, unit quaternion (w, x, y, z), body to ground.
    pub(crate) orientation_wxyz: [f64; 4],
    /// The same as a rotation matrix (row-major; columns are the body axes in ground axes).
    pub(crate) rotation: [[f64; 3]; 3],
}

/// A marker: body, position and orientation in that body's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct MarkerExport {
    /// Body name (`ground` for the ground).
    pub(crate) body: String,
    /// Position in the body frame (centre of mass, body axes), m; ground coordinates on the
    /// ground.
    pub(crate) position_body_m: [f64; 3],
    /// Orientation relative to the body axes (w, x, y, z).
    pub(crate) orientation_wxyz: [f64; 4],
    /// Position at equilibrium, m (moving frame).
    pub(crate) position_m: [f64; 3],
}

/// A stiffness characteristic: a constant, or a force–displacement table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum CharacteristicExport {
    /// f = k·x.
    Linear(f64),
    /// Piecewise-linear f(x) through the points, extrapolated with the end slopes.
    Table {
        /// Displacements (m or rad).
        x: Vec<f64>,
        /// Forces or moments (N or N·m).
        f: Vec<f64>,
    },
}

/// The parameters of an element's law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)] // one per element of one export
pub(crate) enum LawExport {
    /// Six-axis bushing (also the air springs).
    Bushing {
        /// Along marker-i x, y, z.
        stiffness_n_per_m: [CharacteristicExport; 3],
        /// Along marker-i x, y, z, N·s/m.
        damping_n_s_per_m: [f64; 3],
        /// About marker-i x, y, z.
        rotational_stiffness_n_m_per_rad: [CharacteristicExport; 3],
        /// About marker-i x, y, z, N·m·s/rad.
        rotational_damping_n_m_s_per_rad: [f64; 3],
        /// Force on body j at zero deflection, marker-i axes, N.
        preload_force_n: [f64; 3],
        /// Moment on body j at zero rotation, marker-i axes, N·m.
        preload_moment_n_m: [f64; 3],
    },
    /// Point-to-point spring–damper (also the traction rods).
    PointToPoint {
        /// Free length L₀, m.
        free_length_m: f64,
        /// Tension vs elongation.
        stiffness_n_per_m: CharacteristicExport,
        /// On the length rate, N·s/m.
        damping_n_s_per_m: f64,
        /// Tension at the free length, N.
        preload_n: f64,
    },
    /// One-sided stop.
    BumpStop {
        /// Closing direction, marker-i axes (unit).
        axis: [f64; 3],
        /// Free travel, m.
        gap_m: f64,
        /// Push vs penetration.
        stiffness_n_per_m: CharacteristicExport,
        /// While in contact, N·s/m.
        damping_n_s_per_m: f64,
    },
}

/// One force element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ElementExport {
    /// Name, e.g. `front.air_spring.left`.
    pub(crate) name: String,
    /// `bushing`, `air spring`, `traction rod`, `spring-damper` or `bump stop`.
    #[serde(rename = "type")]
    pub(crate) kind: String,
    /// Marker i (the base; deflections are measured in its axes).
    pub(crate) marker_i: MarkerExport,
    /// Marker j (the load acts on its body).
    pub(crate) marker_j: MarkerExport,
    /// The law's parameters.
    pub(crate) parameters: LawExport,
    /// The force law in words.
    pub(crate) force_law: String,
    /// Where the force acts.
    pub(crate) force_point: String,
    /// Whether the element carries load at equilibrium (a stop within its gap does not).
    pub(crate) active_at_equilibrium: bool,
    /// Load on body j at equilibrium, ground axes.
    pub(crate) load_at_equilibrium: LoadExport,
}

/// A force at a point and a couple, ground axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct LoadExport {
    /// Force, N.
    pub(crate) force_n: [f64; 3],
    /// Couple, N·m.
    pub(crate) moment_n_m: [f64; 3],
    /// Point of the force, m (moving frame).
    pub(crate) point_m: [f64; 3],
}

/// Per contact axis (radial, rolling, axial).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct AxesExport {
    /// Along the radial axis e_r.
    pub(crate) radial: f64,
    /// Along the rolling (longitudinal) axis e_x.
    pub(crate) rolling: f64,
    /// Along the axial (lateral) axis e_y.
    pub(crate) axial: f64,
}

/// One tyre contact linearised at equilibrium.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct TyreExport {
    /// Name, e.g. `front.driving.leading_left`.
    pub(crate) name: String,
    /// `driving`, `guide` or `stable`.
    pub(crate) kind: String,
    /// The carrier body (gearbox or bogie frame).
    pub(crate) carrier: String,
    /// The wheel-centre marker on the carrier (where the linear load acts).
    pub(crate) wheel_centre: MarkerExport,
    /// Index of the spin state among the extra states.
    pub(crate) spin_state: usize,
    /// Spin inertia about the axle, kg·m².
    pub(crate) spin_inertia_kg_m2: f64,
    /// Spin at equilibrium Ω₀ (free rolling), rad/s.
    pub(crate) spin_rad_per_s: f64,
    /// Radial deflection at equilibrium, m.
    pub(crate) deflection_m: f64,
    /// Contact point at equilibrium, m.
    pub(crate) contact_point_m: [f64; 3],
    /// Contact frame, ground axes: radial e_r (surface normal towards the wheel).
    pub(crate) radial_axis: [f64; 3],
    /// Rolling axis e_x.
    pub(crate) rolling_axis: [f64; 3],
    /// Axial axis e_y = e_r × e_x.
    pub(crate) axial_axis: [f64; 3],
    /// −e_aᵀ (∂F/∂c) e_a per contact axis, N/m (wheel-centre displacement along the axis).
    pub(crate) stiffness_n_per_m: AxesExport,
    /// −e_aᵀ (∂F/∂v) e_a per contact axis, N·s/m (wheel-centre velocity along the axis).
    pub(crate) damping_n_s_per_m: AxesExport,
    /// Load at equilibrium: force (N, 3), moment about the wheel centre (N·m, 3), ground axes,
    /// spin acceleration (rad/s²).
    pub(crate) load0: [f64; 7],
    /// J, 7 rows (load) × 13 columns (inputs), see `law`.
    pub(crate) jacobian: Vec<[f64; 13]>,
    /// The surface it runs on: `left_running`, `right_running`, `left_wall`, `right_wall`.
    pub(crate) surface: String,
    /// J_r, 7 rows (load) × 2 columns: the surface's value u (m) and slope du/dx, see `law`.
    pub(crate) rail_jacobian: Vec<[f64; 2]>,
    /// The linear law in words.
    pub(crate) law: String,
}

/// Our modal results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ModesExport {
    /// Car-body modes of the Fiala model linearised at equilibrium.
    pub(crate) fiala_car_body: Vec<ModeExport>,
    /// Car-body modes of the linear-tyre model.
    pub(crate) linear_tyres_car_body: Vec<ModeExport>,
    /// Every oscillatory mode of the linear-tyre model, by natural frequency.
    pub(crate) linear_tyres_all: Vec<ModeExport>,
}

/// One mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ModeExport {
    /// Car-body label, or `body.dof` of the dominant coordinate.
    pub(crate) label: String,
    /// Natural frequency |λ|/2π, Hz.
    pub(crate) natural_frequency_hz: f64,
    /// Damped frequency Im λ/2π, Hz.
    pub(crate) damped_frequency_hz: f64,
    /// Damping ratio −Re λ/|λ|.
    pub(crate) damping_ratio: f64,
    /// Dominant coordinate, `body.dof`.
    pub(crate) dominant: String,
    /// The car body's share of the mass-weighted mode shape.
    pub(crate) car_body_share: f64,
}

const BUSHING_LAW: &str = "d = Ri^T (pj - pi) in marker-i axes (Ri: orientation of marker i, \
pi, pj: the marker origins); d_dot = Ri^T (vj - vi) - (Ri^T wi) x d; f = preload_force - \
K(d) - C d_dot per axis. Rotation: (w, v) = qi^-1 qj (marker quaternions, w >= 0), theta = 2 v; \
g = Krot(theta) - preload_moment per axis; m = -(w g + v x g) - Crot (Ri^T (wj - wi)). Body j \
gets the force Ri f and the couple Ri m; body i gets the opposite force at the same point and \
the opposite couple.";
const BUSHING_POINT: &str = "the origin of marker j (pj), for both bodies";
const P2P_LAW: &str = "L = |pj - pi|, n = (pj - pi)/L, T = preload + K(L - L0) + C n.(vj - vi); \
body j gets -T n, body i gets +T n (along the line of the two points).";
const P2P_POINT: &str = "the origin of marker j (pj), for both bodies (on the line, so equivalent \
to pi for body i)";
const STOP_LAW: &str = "a = Ri axis, s = a.(pj - pi) - gap; for s > 0: push = max(0, K(s) + C \
a.(vj - vi - wi x (pj - pi))), body j gets -push a, body i +push a; no load for s <= 0.";
const TYRE_LAW: &str = "[F; M; spin_rate] = load0 + J u with u = [c - c0 (3), theta (3), v (3), \
w (3), spin - spin0 (1)]: c the wheel-centre position, theta the rotation vector of R R0^T \
(carrier orientation against equilibrium, ground axes), v the wheel-centre velocity, w the \
carrier's angular velocity (ground axes), spin the wheel's absolute spin about its axle (an \
extra first-order state per tyre). F acts on the carrier at the wheel centre c, M is a couple \
on the carrier, the ground takes the reaction; spin_rate is d(spin)/dt. J is the central \
finite difference (steps 1e-6 m, rad, m/s, rad/s; 1e-6 max(1, |spin0|) rad/s) of the Fiala \
contact's load at equilibrium; with run.linear_tyres this is exactly our contact law. With a \
prescribed profile u(x) on the tyre's surface, the load gains J_r [u(x); du/dx(x)] at the track \
coordinate x = V t + c0_x (J_r: the central difference, steps 1e-6 m and 1e-6, of the Fiala load \
in the surface's value and slope with the wheel at equilibrium).";

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn mat(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]])
}

fn quat(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

fn characteristic(c: &Characteristic) -> CharacteristicExport {
    match c {
        Characteristic::Linear(k) => CharacteristicExport::Linear(*k),
        Characteristic::Table(t) => {
            CharacteristicExport::Table { x: t.xs().to_vec(), f: t.ys().to_vec() }
        }
    }
}

fn load(w: &Wrench) -> LoadExport {
    LoadExport { force_n: arr(&w.force_n), moment_n_m: arr(&w.moment_nm), point_m: arr(&w.point_m) }
}

/// Builds the export of `description` (settles the model; runs both modal analyses).
pub(crate) fn build(
    description: &VehicleDescription,
    source: &str,
) -> Result<ModelExport, monorail_vehicle::VehicleError> {
    let mut description = description.clone();
    description.run.linear_tyres = false;
    let mut model = VehicleModel::new(&description)?;
    let equilibrium = model.settle()?;
    let y = equilibrium.state.clone();
    let fiala_modal = model.modal_analysis()?;
    let contacts = model.linearised_contacts(&y);
    let mut linear_description = description.clone();
    linear_description.run.linear_tyres = true;
    let mut linear_model = VehicleModel::new(&linear_description)?;
    let linear_modal = linear_model.modal_analysis()?;
    let response = free_response(&mut linear_model, description.run.step_s)?;
    let rail_responses = rail_responses(&description, &mut linear_model)?;

    let mbs = model.system_mut().multibody_mut();
    let mut wrenches = vec![Wrench::ZERO; mbs.n_elements()];
    mbs.element_wrenches_into(0.0, &y, &mut wrenches)?;
    let mbs = model.system().multibody();
    let bodies: Vec<BodyExport> = (0..mbs.n_bodies())
        .map(|k| {
            let id = mbs.free_body(k);
            let (p, q) = mbs.body_pose(&y, id);
            BodyExport {
                name: mbs.body_name(id).to_owned(),
                mass_kg: mbs.body_mass_kg(id),
                inertia_kg_m2: mat(&mbs.body_inertia_kg_m2(id)),
                position_m: arr(&p),
                orientation_wxyz: quat(&q),
                rotation: mat(&q.to_rotation_matrix().into_inner()),
            }
        })
        .collect();
    let marker = |m| {
        let d = mbs.marker_description(m);
        MarkerExport {
            body: mbs.body_name(d.body).to_owned(),
            position_body_m: arr(&d.local_position_m),
            orientation_wxyz: quat(&d.local_orientation),
            position_m: arr(&mbs.marker_kinematics(&y, m).position_m),
        }
    };
    let mut elements = Vec::new();
    for id in mbs.element_ids() {
        let Some(law) = mbs.element_law(id) else { continue };
        let [i, j] = mbs.element_markers(id);
        let wrench = &wrenches[id.index()];
        let active = wrench.force_n.norm() > 0.0 || wrench.moment_nm.norm() > 0.0;
        let (parameters, force_law, force_point) = match law {
            ElementLaw::Bushing(b) => (
                LawExport::Bushing {
                    stiffness_n_per_m: [0, 1, 2].map(|a| characteristic(&b.stiffness_n_per_m[a])),
                    damping_n_s_per_m: b.damping_n_s_per_m,
                    rotational_stiffness_n_m_per_rad: [0, 1, 2]
                        .map(|a| characteristic(&b.rotational_stiffness_nm_per_rad[a])),
                    rotational_damping_n_m_s_per_rad: b.rotational_damping_nm_s_per_rad,
                    preload_force_n: arr(&b.preload_force_n),
                    preload_moment_n_m: arr(&b.preload_moment_nm),
                },
                BUSHING_LAW,
                BUSHING_POINT,
            ),
            ElementLaw::PointToPoint(p) => (
                LawExport::PointToPoint {
                    free_length_m: p.free_length_m,
                    stiffness_n_per_m: characteristic(&p.stiffness_n_per_m),
                    damping_n_s_per_m: p.damping_n_s_per_m,
                    preload_n: p.preload_n,
                },
                P2P_LAW,
                P2P_POINT,
            ),
            ElementLaw::BumpStop(s) => (
                LawExport::BumpStop {
                    axis: arr(&s.axis),
                    gap_m: s.gap_m,
                    stiffness_n_per_m: characteristic(&s.stiffness_n_per_m),
                    damping_n_s_per_m: s.damping_n_s_per_m,
                },
                STOP_LAW,
                BUSHING_POINT,
            ),
        };
        elements.push(ElementExport {
            name: mbs.element_name(id).to_owned(),
            kind: mbs.element_kind(id).to_owned(),
            marker_i: marker(i),
            marker_j: marker(j),
            parameters,
            force_law: force_law.to_owned(),
            force_point: force_point.to_owned(),
            active_at_equilibrium: active,
            load_at_equilibrium: load(wrench),
        });
    }
    let tyres = model
        .tyres()
        .iter()
        .zip(&contacts)
        .map(|(info, c)| tyre_export(&model, info, c, &marker))
        .collect();
    let car = model.car_body();
    let g = mbs.gravity_m_per_s2();
    Ok(ModelExport {
        schema: SCHEMA.to_owned(),
        source: source.to_owned(),
        load_case: description.vehicle.payload.load_case.name().to_owned(),
        speed_m_per_s: description.run.speed_m_per_s,
        gravity_m_per_s2: arr(&g),
        total_mass_kg: bodies.iter().map(|b| b.mass_kg).sum(),
        equilibrium: EquilibriumExport {
            iterations: equilibrium.iterations,
            max_force_residual_n: equilibrium.max_force_residual_n,
            max_moment_residual_n_m: equilibrium.max_moment_residual_n_m,
            weight_n: equilibrium.weight_n,
        },
        bodies,
        elements,
        tyres,
        modes: ModesExport {
            fiala_car_body: car_body_modes(&fiala_modal),
            linear_tyres_car_body: car_body_modes(&linear_modal),
            linear_tyres_all: all_modes(&linear_model, &linear_modal, car),
        },
        response,
        rail_responses,
    })
}

fn surface_name(surface: ContactSurface) -> &'static str {
    match surface {
        ContactSurface::LeftRunning => "left_running",
        ContactSurface::RightRunning => "right_running",
        ContactSurface::LeftWall => "left_wall",
        ContactSurface::RightWall => "right_wall",
    }
}

fn profile_export(p: &RailProfile) -> ProfileExport {
    match *p {
        RailProfile::Bump { start_m, length_m, height_m } => {
            ProfileExport::Bump { start_m, length_m, height_m }
        }
        RailProfile::SweptSine {
            start_m,
            length_m,
            amplitude_m,
            start_wavenumber_per_m,
            end_wavenumber_per_m,
        } => ProfileExport::SweptSine {
            start_m,
            length_m,
            amplitude_m,
            start_wavenumber_per_m,
            end_wavenumber_per_m,
        },
        RailProfile::Uniform { .. } => {
            unreachable!("invariant: the export prescribes no uniform offset")
        }
    }
}

/// The rail-excited responses (see [`RailResponseExport`]): a bump on the left running surface
/// and a swept sine on the left side wall, each with the settled linear-tyre `linear_model` and
/// with the Fiala model of `description` (irregularity and girder joints off).
fn rail_responses(
    description: &VehicleDescription,
    linear_model: &mut VehicleModel,
) -> Result<Vec<RailResponseExport>, monorail_vehicle::VehicleError> {
    let mut fiala_description = description.clone();
    fiala_description.run.linear_tyres = false;
    fiala_description.irregularity.running_psd_scale = 0.0;
    fiala_description.irregularity.wall_psd_scale = 0.0;
    fiala_description.irregularity.joint_step_m = 0.0;
    let mut fiala_model = VehicleModel::new(&fiala_description)?;
    let equilibrium = linear_model.settle()?;
    let lead_m = (0..linear_model.tyres().len())
        .filter_map(|k| linear_model.linear_contact(k).map(|c| c.centre_m.x))
        .fold(f64::NEG_INFINITY, f64::max);
    let start_m = lead_m + PROFILE_LEAD_M;
    let speed = description.run.speed_m_per_s;
    let cases = [
        (
            "bump on the left running surface",
            ContactSurface::LeftRunning,
            RailProfile::Bump { start_m, length_m: BUMP_LENGTH_M, height_m: BUMP_HEIGHT_M },
        ),
        (
            "swept sine on the left side wall",
            ContactSurface::LeftWall,
            RailProfile::SweptSine {
                start_m,
                length_m: speed * RESPONSE_DURATION_S,
                amplitude_m: SWEEP_AMPLITUDE_M,
                start_wavenumber_per_m: SWEEP_FREQUENCIES_HZ[0] / speed,
                end_wavenumber_per_m: SWEEP_FREQUENCIES_HZ[1] / speed,
            },
        ),
    ];
    let step_s = description.run.step_s;
    let fiala_equilibrium = fiala_model.settle()?;
    let mut out = Vec::new();
    for (name, surface, profile) in cases {
        linear_model.set_rail_profile(surface, Some(profile));
        let linear = simulate(linear_model, &equilibrium.state, step_s);
        linear_model.set_rail_profile(surface, None);
        let (time_s, linear_tyres) = linear?;
        fiala_model.set_rail_profile(surface, Some(profile));
        let fiala = simulate(&mut fiala_model, &fiala_equilibrium.state, step_s);
        fiala_model.set_rail_profile(surface, None);
        let (_, fiala) = fiala?;
        out.push(RailResponseExport {
            name: name.to_owned(),
            surface: surface_name(surface).to_owned(),
            profile: profile_export(&profile),
            integrator: "rk4".to_owned(),
            step_s,
            bodies: RAIL_RESPONSE_BODIES.map(str::to_owned).to_vec(),
            time_s,
            linear_tyres,
            fiala,
        });
    }
    Ok(out)
}

/// Integrates `model` from its equilibrium `y0` at rest for the response's duration (RK4 at
/// `step_s`); returns the output times and, per output, the [`RAIL_RESPONSE_BODIES`]'
/// displacements and rotation vectors against `y0`.
#[allow(clippy::type_complexity)]
fn simulate(
    model: &mut VehicleModel,
    y0: &[f64],
    step_s: f64,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), monorail_vehicle::VehicleError> {
    let ids: Vec<BodyId> = RAIL_RESPONSE_BODIES
        .iter()
        .map(|name| {
            model
                .bodies()
                .iter()
                .find(|b| b.name == *name)
                .map(|b| b.id)
                .expect("invariant: the vehicle has a car body and two bogie frames")
        })
        .collect();
    let mbs = model.system().multibody();
    let poses: Vec<_> = ids.iter().map(|&id| mbs.body_pose(y0, id)).collect();
    let mut rk4 = monorail_dynamics::Rk4::new(y0.len(), &monorail_dynamics::Rk4Config { step_s })?;
    let config = monorail_dynamics::IntegrateConfig {
        t_start_s: 0.0,
        t_end_s: RESPONSE_DURATION_S,
        output_interval_s: RESPONSE_OUTPUT_S,
        wall_clock_budget: None,
        max_steps: None,
    };
    let mut time_s = Vec::new();
    let mut rows = Vec::new();
    let mut sink = |sys: &mut monorail_vehicle::VehicleSystem, t: f64, y: &[f64]| {
        let mut row = Vec::with_capacity(6 * ids.len());
        for (&id, (p0, q0)) in ids.iter().zip(&poses) {
            let (p, q) = sys.multibody().body_pose(y, id);
            let d = p - p0;
            let theta = (q * q0.inverse()).scaled_axis();
            row.extend_from_slice(&[d.x, d.y, d.z, theta.x, theta.y, theta.z]);
        }
        time_s.push(t);
        rows.push(row);
    };
    monorail_dynamics::integrate(model.system_mut(), &mut rk4, y0, &config, &mut sink)?;
    Ok((time_s, rows))
}

/// The free response of the settled linear-tyre `model` (see [`ResponseExport`]), RK4 at
/// `step_s`.
fn free_response(
    model: &mut VehicleModel,
    step_s: f64,
) -> Result<ResponseExport, monorail_vehicle::VehicleError> {
    let equilibrium = model.settle()?;
    let car = model.car_body();
    let mbs = model.system().multibody();
    let offset = mbs.body_state_offset(car).expect("invariant: the car body is a free body");
    let (p0, q0) = mbs.body_pose(&equilibrium.state, car);
    let mut y0 = equilibrium.state.clone();
    let w = Vector3::from(KICK_ANGULAR_VELOCITY_RAD_PER_S);
    let w_body = q0.inverse() * w;
    y0[offset + 7..offset + 10].copy_from_slice(&KICK_VELOCITY_M_PER_S);
    y0[offset + 10..offset + 13].copy_from_slice(w_body.as_slice());
    let n = y0.len();
    let mut rk4 = monorail_dynamics::Rk4::new(n, &monorail_dynamics::Rk4Config { step_s })?;
    let config = monorail_dynamics::IntegrateConfig {
        t_start_s: 0.0,
        t_end_s: RESPONSE_DURATION_S,
        output_interval_s: RESPONSE_OUTPUT_S,
        wall_clock_budget: None,
        max_steps: None,
    };
    let mut time_s = Vec::new();
    let mut car_body = Vec::new();
    let mut sink = |sys: &mut monorail_vehicle::VehicleSystem, t: f64, y: &[f64]| {
        let (p, q) = sys.multibody().body_pose(y, car);
        let d = p - p0;
        let theta = (q * q0.inverse()).scaled_axis();
        time_s.push(t);
        car_body.push([d.x, d.y, d.z, theta.x, theta.y, theta.z]);
    };
    let started = std::time::Instant::now();
    monorail_dynamics::integrate(model.system_mut(), &mut rk4, &y0, &config, &mut sink)?;
    let wall_time_s = started.elapsed().as_secs_f64();
    Ok(ResponseExport {
        car_body_velocity_m_per_s: KICK_VELOCITY_M_PER_S,
        car_body_angular_velocity_rad_per_s: KICK_ANGULAR_VELOCITY_RAD_PER_S,
        integrator: "rk4".to_owned(),
        step_s,
        time_s,
        car_body,
        wall_time_s,
    })
}

fn tyre_export(
    model: &VehicleModel,
    info: &monorail_vehicle::TyreInfo,
    c: &LinearContact,
    marker: &dyn Fn(monorail_dynamics::MarkerId) -> MarkerExport,
) -> TyreExport {
    let mbs = model.system().multibody();
    let k = model.tyres().iter().position(|t| t.name == info.name).expect("invariant: own tyre");
    let contact = mbs.user_elements()[k].tyre();
    let wheel = contact.wheel_marker();
    let axes = |f: &dyn Fn(usize) -> f64| AxesExport { radial: f(0), rolling: f(1), axial: f(2) };
    TyreExport {
        name: info.name.clone(),
        kind: info.kind.name().to_owned(),
        carrier: mbs.body_name(mbs.element_bodies(info.element)[1]).to_owned(),
        wheel_centre: marker(wheel),
        spin_state: contact.spin_state(),
        spin_inertia_kg_m2: contact.spin_inertia_kg_m2(),
        spin_rad_per_s: c.spin_rad_per_s,
        deflection_m: c.deflection_m,
        contact_point_m: arr(&c.contact_point_m),
        radial_axis: arr(&c.frame[0]),
        rolling_axis: arr(&c.frame[1]),
        axial_axis: arr(&c.frame[2]),
        stiffness_n_per_m: axes(&|a| c.axis_stiffness_n_per_m(a)),
        damping_n_s_per_m: axes(&|a| c.axis_damping_n_s_per_m(a)),
        load0: c.load0,
        jacobian: (0..7).map(|r| std::array::from_fn(|col| c.jacobian[(r, col)])).collect(),
        surface: surface_name(contact.surface()).to_owned(),
        rail_jacobian: (0..7)
            .map(|r| std::array::from_fn(|col| c.rail_jacobian[(r, col)]))
            .collect(),
        law: TYRE_LAW.to_owned(),
    }
}

fn car_body_modes(modal: &VehicleModal) -> Vec<ModeExport> {
    modal
        .car_body_modes
        .iter()
        .map(|m| ModeExport {
            label: m.label.to_owned(),
            natural_frequency_hz: m.natural_frequency_hz,
            damped_frequency_hz: m.damped_frequency_hz,
            damping_ratio: m.damping_ratio,
            dominant: format!("car_body.{}", m.dominant_dof.name()),
            car_body_share: m.car_body_share,
        })
        .collect()
}

fn all_modes(model: &VehicleModel, modal: &VehicleModal, car: BodyId) -> Vec<ModeExport> {
    let mbs = model.system().multibody();
    let car_idx = car.free_index().expect("invariant: the car body is a free body");
    modal
        .report
        .modes
        .iter()
        .filter(|m| m.oscillatory)
        .map(|m| {
            let dominant = match m.dominant {
                ModeDof::Body { body, dof } => format!("{}.{}", mbs.body_name(body), dof.name()),
                ModeDof::Extra { index } => format!("extra[{index}]"),
            };
            ModeExport {
                label: dominant.clone(),
                natural_frequency_hz: m.natural_frequency_hz,
                damped_frequency_hz: m.damped_frequency_hz,
                damping_ratio: m.damping_ratio,
                dominant,
                car_body_share: m
                    .shares
                    .get(6 * car_idx..6 * car_idx + 6)
                    .map_or(0.0, |s| s.iter().sum()),
            }
        })
        .collect()
}

/// Runs `cargo xtask export`.
pub(crate) fn run(args: ExportArgs) -> anyhow::Result<()> {
    let _progress = Progress::init(args.quiet);
    let (description, source) =
        input::load_one_vehicle("export", args.vehicle.as_deref(), args.load_case)?;
    let _lock = crate::output::lock_output_dir(&args.out, "--out")?;
    let export = build(&description, &source)
        .map_err(|err| crate::output::input_error(format!("{source}: {err}")))?;
    let mut text = serde_json::to_string_pretty(&export)?;
    text.push('\n');
    let path = args.out.join("model.json");
    write_atomic(&path, text.as_bytes())?;
    println!(
        "{} bodies, {} elements, {} tyres, {:.1} kg; car-body modes (Fiala / linear tyres):",
        export.bodies.len(),
        export.elements.len(),
        export.tyres.len(),
        export.total_mass_kg
    );
    for (a, b) in export.modes.fiala_car_body.iter().zip(&export.modes.linear_tyres_car_body) {
        println!(
            "  {:<28} {:>8.4} Hz {:>7.4}   {:>8.4} Hz {:>7.4}",
            a.label,
            a.natural_frequency_hz,
            a.damping_ratio,
            b.natural_frequency_hz,
            b.damping_ratio
        );
    }
    println!("written {}", path.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn export() -> ModelExport {
        build(&VehicleDescription::safege_default(), "test").expect("export")
    }

    #[test]
    fn export_round_trips_and_its_masses_sum_to_the_vehicle() {
        let e = export();
        let text = serde_json::to_string(&e).expect("serialise");
        let back: ModelExport = serde_json::from_str(&text).expect("parse");
        assert_eq!(back, e);
        let d = VehicleDescription::safege_default();
        let total = d.vehicle.total_mass_kg();
        assert!((e.total_mass_kg - total).abs() < 1e-9 * total, "{} vs {total}", e.total_mass_kg);
        let sum: f64 = e.bodies.iter().map(|b| b.mass_kg).sum();
        assert_eq!(sum, e.total_mass_kg);
        assert_eq!(e.tyres.len(), 24);
        assert_eq!(e.schema, SCHEMA);
    }

    #[test]
    fn exported_loads_balance_gravity() {
        // At equilibrium every body's element loads (built-in and linearised tyres) balance its
        // weight: the sum over the whole vehicle of the ground's reactions (traction control,
        // tyres) carries the weight to within the equilibrium tolerance.
        let e = export();
        let mut vertical = 0.0;
        for el in &e.elements {
            let on_ground_i = el.marker_i.body == "ground";
            let on_ground_j = el.marker_j.body == "ground";
            if on_ground_i {
                vertical += el.load_at_equilibrium.force_n[2];
            } else if on_ground_j {
                vertical -= el.load_at_equilibrium.force_n[2];
            }
        }
        vertical += e.tyres.iter().map(|t| t.load0[2]).sum::<f64>();
        let weight = e.total_mass_kg * 9.80665;
        assert!((vertical - weight).abs() < 1e-8 * weight, "{vertical} vs {weight}");
        // Every stop is open at the default equilibrium.
        for el in &e.elements {
            if el.kind == "bump stop" {
                assert!(!el.active_at_equilibrium, "{} closed", el.name);
            }
        }
    }

    /// The reference modes of the same car built in Exudyn from this export
    /// (`bash validation/exudyn/run.sh`; docs/validation.md).
    const EXUDYN_MODES: &str = include_str!("../../fixtures/exudyn/modes.json");

    #[test]
    fn exudyn_fixture_matches_our_car_body_modes() {
        let fixture: serde_json::Value = serde_json::from_str(EXUDYN_MODES).expect("fixture");
        let frequency_tolerance = fixture["frequency_tolerance"].as_f64().expect("tolerance");
        let damping_tolerance = fixture["damping_tolerance"].as_f64().expect("tolerance");
        // The targets of the cross-check: 0.5 % in frequency, 2 % in damping ratio.
        assert_eq!((frequency_tolerance, damping_tolerance), (0.005, 0.02));
        // The exported equilibrium is one of Exudyn's equations too (N against a 190 kN weight).
        assert!(fixture["equilibrium_force_residual_n"].as_f64().expect("residual") < 1e-3);
        let reference = fixture["car_body_modes"].as_array().expect("modes");
        let e = export();
        assert_eq!(reference.len(), e.modes.linear_tyres_car_body.len());
        for ours in &e.modes.linear_tyres_car_body {
            let theirs = reference
                .iter()
                .find(|m| m["label"] == ours.label.as_str())
                .unwrap_or_else(|| panic!("{}: not in the Exudyn fixture", ours.label));
            let f = theirs["natural_frequency_hz"].as_f64().expect("frequency");
            let zeta = theirs["damping_ratio"].as_f64().expect("damping");
            let df = (ours.natural_frequency_hz - f).abs() / f;
            let dz = (ours.damping_ratio - zeta).abs() / zeta;
            assert!(
                df <= frequency_tolerance,
                "{}: {} vs {f} Hz",
                ours.label,
                ours.natural_frequency_hz
            );
            assert!(
                dz <= damping_tolerance,
                "{}: zeta {} vs {zeta}",
                ours.label,
                ours.damping_ratio
            );
        }
    }

    #[test]
    fn exudyn_fixture_matches_our_free_response() {
        // The same kick integrated by Exudyn (RK44 at the same step): within 1 % of each
        // coordinate's peak (measured: 1.2e-8; the codes integrate the same equations with
        // the same scheme, so only the rotation parametrisation's round-off differs).
        let fixture: serde_json::Value = serde_json::from_str(EXUDYN_MODES).expect("fixture");
        let theirs = fixture["response"]["car_body"].as_array().expect("response");
        let times = fixture["response"]["time_s"].as_array().expect("times");
        let e = export();
        assert_eq!(theirs.len(), e.response.car_body.len());
        for (t, ours) in times.iter().zip(&e.response.time_s) {
            assert!((t.as_f64().expect("time") - ours).abs() < 1e-9);
        }
        for k in 0..6 {
            let peak = e.response.car_body.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
            assert!(peak > 0.0, "coordinate {k} not excited");
            for (row, ours) in theirs.iter().zip(&e.response.car_body) {
                let value = row[k].as_f64().expect("value");
                assert!(
                    (value - ours[k]).abs() <= 0.01 * peak,
                    "coordinate {k}: {value} vs {}",
                    ours[k]
                );
            }
        }
    }

    #[test]
    fn exudyn_fixture_matches_our_rail_excited_responses() {
        // The bump on the left running surface and the swept sine on the left side wall,
        // linear tyres in both codes, RK4 at the same step: within 1 % of each coordinate's
        // peak, the stated target (measured: see docs/validation.md; the codes integrate the
        // same equations with the same scheme and the profile in the same closed form, so only
        // the rotation parametrisation's round-off differs, as in the free response).
        let fixture: serde_json::Value = serde_json::from_str(EXUDYN_MODES).expect("fixture");
        let cases = fixture["rail_responses"].as_array().expect("rail responses");
        let e = export();
        assert_eq!(cases.len(), e.rail_responses.len());
        assert_eq!(cases.len(), 2);
        for (theirs, ours) in cases.iter().zip(&e.rail_responses) {
            assert_eq!(theirs["name"], ours.name.as_str());
            let rows = theirs["response"].as_array().expect("response");
            assert_eq!(rows.len(), ours.linear_tyres.len());
            let times = theirs["time_s"].as_array().expect("times");
            for (t, o) in times.iter().zip(&ours.time_s) {
                assert!((t.as_f64().expect("time") - o).abs() < 1e-9);
            }
            for k in 0..6 * ours.bodies.len() {
                let peak = ours.linear_tyres.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
                assert!(peak > 0.0, "{}: coordinate {k} not excited", ours.name);
                for (row, o) in rows.iter().zip(&ours.linear_tyres) {
                    let value = row[k].as_f64().expect("value");
                    assert!(
                        (value - o[k]).abs() <= 0.01 * peak,
                        "{}: coordinate {k}: {value} vs {}",
                        ours.name,
                        o[k]
                    );
                }
            }
        }
    }

    #[test]
    fn rail_excitation_reaches_every_wheel_at_its_own_time() {
        // The bump starts ahead of the leading wheel: nothing moves before it arrives, and the
        // car body's bounce then responds in the direction of the bump (up) in both models.
        let e = export();
        let bump = &e.rail_responses[0];
        let ProfileExport::Bump { start_m, .. } = bump.profile else { panic!("not a bump") };
        let lead = e.tyres.iter().map(|t| t.wheel_centre.position_m[0]).fold(f64::MIN, f64::max);
        let arrival_s = (start_m - lead) / e.speed_m_per_s;
        for (t, row) in bump.time_s.iter().zip(&bump.linear_tyres) {
            if *t < arrival_s - 1e-9 {
                assert!(row.iter().all(|x| x.abs() < 1e-12), "moved at {t} s: {row:?}");
            }
        }
        for rows in [&bump.linear_tyres, &bump.fiala] {
            let z_max = rows.iter().map(|r| r[2]).fold(f64::MIN, f64::max);
            let z_min = rows.iter().map(|r| r[2]).fold(f64::MAX, f64::min);
            assert!(z_max > 0.0 && z_max > -z_min, "bounce {z_min}..{z_max}");
        }
    }

    #[test]
    fn export_modes_agree_between_fiala_and_linear_tyres() {
        let e = export();
        assert_eq!(e.modes.fiala_car_body.len(), e.modes.linear_tyres_car_body.len());
        for (a, b) in e.modes.fiala_car_body.iter().zip(&e.modes.linear_tyres_car_body) {
            // Tolerance: see crates/monorail-vehicle/tests/linear_tyres.rs (1e-5).
            let df = (a.natural_frequency_hz - b.natural_frequency_hz).abs();
            assert!(df < 1e-5 * a.natural_frequency_hz, "{}", a.label);
        }
        assert!(e.modes.linear_tyres_all.len() > e.modes.linear_tyres_car_body.len());
    }
}
