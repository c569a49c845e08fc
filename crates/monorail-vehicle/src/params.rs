//! The vehicle description: serde types for the TOML file (unknown fields rejected) and their
//! validation.
//!
//! A description has three parts (docs/method.md §2): the physical vehicle ([`VehicleParams`]:
//! bodies, geometry, every force element and tyre, sensor points, guideway), the track condition
//! ([`IrregularityParams`]) and the run options ([`RunConfig`]). In the file all seven tables sit
//! at the top level: `car_body`, `sensors`, `traction_control`, `bogie`, `front`, `rear`,
//! `guideway`, `irregularity`, `run`.
//!
//! Coordinates (docs/method.md §1.2): x forward, y to the left, z up; z = 0 is the running surface.
//! Car-body quantities are given relative to the car centre (x = 0 midway between the bogies);
//! bogie quantities relative to the bogie centre on the running surface. One bogie layout serves
//! both bogies; the right-hand member of every left/right pair is the mirror image (y → −y) of
//! the left one given in the file, and the rear gearbox is the mirror image (x → −x) of the front
//! one. Elastic elements and tyres are given per bogie (`front`, `rear`): they are what the
//! parameter catalogue (docs/method.md §2.3) scales.

use serde::{Deserialize, Serialize};

use crate::error::VehicleError;

/// The vehicle's default description file, compiled in (`data/vehicle.toml`).
const SAFEGE_DEFAULT_TOML: &str = include_str!("../data/vehicle.toml");

/// Mass, inertia and centre of gravity of one rigid body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyParams {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Principal moments (Ixx, Iyy, Izz) about the centre of gravity, body axes parallel to the
    /// track axes at the nominal pose, kg·m².
    pub inertia_kg_m2: [f64; 3],
    /// Products of inertia (Ixy, Ixz, Iyz) in the same axes, kg·m² (default zero). The tensor
    /// has −Ixy etc. off the diagonal.
    #[serde(default)]
    pub inertia_products_kg_m2: [f64; 3],
    /// Centre of gravity at the nominal pose, m (car or bogie coordinates, see the module doc).
    pub cg_m: [f64; 3],
}

impl BodyParams {
    /// The symmetric inertia tensor about the centre of gravity, kg·m².
    pub fn inertia_tensor_kg_m2(&self) -> [[f64; 3]; 3] {
        let [ixx, iyy, izz] = self.inertia_kg_m2;
        let [ixy, ixz, iyz] = self.inertia_products_kg_m2;
        [[ixx, -ixy, -ixz], [-ixy, iyy, -iyz], [-ixz, -iyz, izz]]
    }

    /// The mirror image in the x–z plane (y → −y): the right-hand twin of a left-hand body.
    pub fn mirrored_y(&self) -> BodyParams {
        let [ixy, ixz, iyz] = self.inertia_products_kg_m2;
        let [x, y, z] = self.cg_m;
        BodyParams { inertia_products_kg_m2: [-ixy, ixz, -iyz], cg_m: [x, -y, z], ..self.clone() }
    }

    /// The mirror image in the y–z plane (x → −x): the rear twin of a front body.
    pub fn mirrored_x(&self) -> BodyParams {
        let [ixy, ixz, iyz] = self.inertia_products_kg_m2;
        let [x, y, z] = self.cg_m;
        BodyParams { inertia_products_kg_m2: [-ixy, -ixz, iyz], cg_m: [-x, y, z], ..self.clone() }
    }
}

/// Car-body floor points where accelerations are recorded (car coordinates, m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorParams {
    /// Floor above the front bogie, m.
    pub front_m: [f64; 3],
    /// Floor at the car centre, m.
    pub centre_m: [f64; 3],
    /// Floor above the rear bogie, m.
    pub rear_m: [f64; 3],
}

/// The traction controller that holds the car on its schedule x = V·t, modelled as a soft
/// longitudinal spring–damper between the car body and the frame moving at V.
///
/// Without it the free-rolling vehicle has no longitudinal stiffness (tyre forces depend on slip
/// velocities only), so static equilibrium would be singular in x.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TractionControlParams {
    /// Longitudinal stiffness, N/m.
    pub stiffness_n_per_m: f64,
    /// Longitudinal damping, N·s/m.
    pub damping_n_s_per_m: f64,
}

/// Geometry and masses of one bogie with its suspension beams and bolster, bogie coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BogieLayout {
    /// Distance between the two bogie centres, m (front bogie at +half, rear at −half).
    pub centre_distance_m: f64,
    /// Bogie frame (inside the box girder). Its inertia excludes the guide and stable wheels'
    /// spin inertia, which belongs to the wheels' spin states.
    pub frame: BodyParams,
    /// Front gearbox unit (gearbox, axle, two running tyres); the rear unit is its x-mirror.
    /// Its inertia excludes the two tyres' spin inertia.
    pub gearbox: BodyParams,
    /// The suspension beam (hanger through the slot): one per bogie, on the centreline
    /// (cg y = 0), pinned to the frame and spanning both air springs.
    pub suspension_beam: BodyParams,
    /// Bolster on the car roof.
    pub bolster: BodyParams,
    /// Attachment points and wheel positions.
    pub geometry: BogieGeometry,
}

/// Attachment points of the bogie's force elements and its wheels, bogie coordinates, m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BogieGeometry {
    /// Lateral offset of the two rubber bushings of each gearbox (at ±y on the axle line), m.
    pub gearbox_bushing_y_m: f64,
    /// Lateral offset of the two running tyres on each gearbox axle (half the gauge), m.
    pub driving_wheel_y_m: f64,
    /// Longitudinal offset of the guide wheels from the bogie centre (±x), m.
    pub guide_wheel_x_m: f64,
    /// Height of the guide-wheel centres, m.
    pub guide_wheel_z_m: f64,
    /// Longitudinal offset of the stable wheels from the bogie centre (±x), m.
    pub stable_wheel_x_m: f64,
    /// Height of the stable-wheel centres, m.
    pub stable_wheel_z_m: f64,
    /// Height of the pendulum pins that join both suspension beams to the frame (at x = y = 0), m.
    pub pendulum_pin_z_m: f64,
    /// Lateral offset of the two air springs (one on each suspension beam), m.
    pub air_spring_y_m: f64,
    /// Height of the air springs' working point, m.
    pub air_spring_z_m: f64,
    /// Height of the bolster's centre mount on the car roof (at x = y = 0), m.
    pub bolster_mount_z_m: f64,
    /// Lateral offset of the two traction rods (bolster to car body, along x), m.
    pub traction_rod_y_m: f64,
    /// Height of the traction rods, m.
    pub traction_rod_z_m: f64,
    /// Length of a traction rod (bolster end at +length/2, car end at −length/2 from the bogie
    /// centre in x), m.
    pub traction_rod_length_m: f64,
}

/// A 6-axis rubber bushing (or a pin modelled as a stiff bushing): linear stiffness and
/// viscous damping per axis, in the axes of the body it is attached to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BushingParams {
    /// Longitudinal stiffness, N/m.
    pub kx_n_per_m: f64,
    /// Lateral stiffness, N/m.
    pub ky_n_per_m: f64,
    /// Vertical stiffness, N/m.
    pub kz_n_per_m: f64,
    /// Longitudinal damping, N·s/m.
    pub cx_n_s_per_m: f64,
    /// Lateral damping, N·s/m.
    pub cy_n_s_per_m: f64,
    /// Vertical damping, N·s/m.
    pub cz_n_s_per_m: f64,
    /// Roll (about x) stiffness, N·m/rad.
    pub k_roll_n_m_per_rad: f64,
    /// Pitch (about y) stiffness, N·m/rad.
    pub k_pitch_n_m_per_rad: f64,
    /// Yaw (about z) stiffness, N·m/rad.
    pub k_yaw_n_m_per_rad: f64,
    /// Roll damping, N·m·s/rad.
    pub c_roll_n_m_s_per_rad: f64,
    /// Pitch damping, N·m·s/rad.
    pub c_pitch_n_m_s_per_rad: f64,
    /// Yaw damping, N·m·s/rad.
    pub c_yaw_n_m_s_per_rad: f64,
}

/// An air spring (secondary suspension): three translational stiffnesses and dampings.
/// Its static load is carried by the levelled air pressure (a preload the model computes), so
/// the stiffnesses are dynamic ones about the levelled height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AirSpringParams {
    /// Longitudinal (shear) stiffness, N/m.
    pub kx_n_per_m: f64,
    /// Lateral (shear) stiffness, N/m.
    pub ky_n_per_m: f64,
    /// Vertical stiffness, N/m.
    pub kz_n_per_m: f64,
    /// Longitudinal damping, N·s/m.
    pub cx_n_s_per_m: f64,
    /// Lateral damping (the secondary lateral damper acting across the spring), N·s/m.
    pub cy_n_s_per_m: f64,
    /// Vertical damping (orifice or vertical damper), N·s/m.
    pub cz_n_s_per_m: f64,
}

/// An axial spring–damper along the current line between its two ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RodParams {
    /// Axial stiffness, N/m.
    pub k_n_per_m: f64,
    /// Axial damping, N·s/m.
    pub c_n_s_per_m: f64,
}

/// A rubber tyre: radial spring–damper (Eq. 8) and Fiala slip forces (Eqs. 9–16).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TyreParams {
    /// Unloaded radius, m.
    pub radius_m: f64,
    /// Tread width, m.
    pub width_m: f64,
    /// Radial stiffness k (Eq. 8), N/m.
    pub kr_n_per_m: f64,
    /// Radial damping d (Eq. 8), N·s/m.
    pub cr_n_s_per_m: f64,
    /// Cornering stiffness C_α = K_y = c_y (Eqs. 15–16), N/rad (per unit tan α).
    pub c_alpha_n_per_rad: f64,
    /// Longitudinal slip stiffness c_x (Eq. 12), N per unit slip.
    pub c_slip_n: f64,
    /// Static friction coefficient μ0 (Eq. 11).
    pub mu_static: f64,
    /// Dynamic (fully sliding) friction coefficient μ1 (Eq. 11), ≤ μ0.
    pub mu_dynamic: f64,
    /// Spin inertia of one wheel about its axle, kg·m².
    pub spin_inertia_kg_m2: f64,
    /// Rated radial load of the tyre, N (a limit the run summary checks, not a force law).
    pub rated_load_n: f64,
    /// Largest admissible radial deflection, m (rim or run-flat contact beyond it).
    pub max_deflection_m: f64,
    /// Rolling-resistance coefficient f_r (rolling-resistance force / radial load), used on a
    /// route (docs/method.md §1.7); straight-track runs keep the paper's model without it.
    #[serde(default)]
    pub rolling_resistance: f64,
    /// Radial run-out e of the tyre (non-uniformity), m: its effective radius is
    /// R + e·cos(θ + φ), θ the rolling angle (distance rolled / R), so the radial deflection
    /// varies once per revolution, at V/(2πR). The phase φ of each tyre is fixed by the
    /// irregularity seed (docs/vehicle.md). Default 0: a perfectly round tyre.
    #[serde(default)]
    pub runout_m: f64,
    /// Radial preload against the side wall at the nominal (centred) pose, N. Required for guide
    /// and stable wheels (their mounting is set so that this preload results); not allowed for
    /// driving wheels, whose load is the vehicle's weight.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preload_n: Option<f64>,
}

impl TyreParams {
    /// Radial deflection at the nominal pose of a side-wall wheel, preload / k_r, m
    /// (`None` for a driving wheel).
    pub fn nominal_side_deflection_m(&self) -> Option<f64> {
        self.preload_n.map(|preload| preload / self.kr_n_per_m)
    }
}

/// Elastic elements and tyres of one bogie: everything the parameter catalogue can scale, plus
/// the joints that complete the load path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuspensionParams {
    /// One of the two rubber bushings of each gearbox (4 per bogie), gearbox axes.
    pub gearbox_bushing: BushingParams,
    /// One of the two air springs (left and right on the suspension beam).
    pub air_spring: AirSpringParams,
    /// The pendulum pin joining the suspension beam to the frame (its bearings lumped),
    /// modelled as a stiff bushing with a soft roll axis (a rubber-bushed pin).
    pub pendulum_pin: BushingParams,
    /// The bolster's centre mount on the car roof, modelled as a stiff bushing (soft in x and in
    /// yaw, which the traction rods carry).
    pub bolster_mount: BushingParams,
    /// One of the two traction rods between bolster and car body.
    pub traction_rod: RodParams,
    /// The 4 driving (running) wheels: pneumatic tyres on the running surfaces.
    pub driving_wheel: TyreParams,
    /// The 4 guide wheels: solid rubber, high on the side walls.
    pub guide_wheel: TyreParams,
    /// The 4 stable wheels: solid rubber, low on the side walls.
    pub stable_wheel: TyreParams,
    /// Travel limits: the air springs' bump and rebound stops and the lateral stops between
    /// bolster and suspension beam.
    pub stops: StopParams,
}

/// Travel limits of one bogie's secondary suspension, as one-sided stops of the multibody
/// core (linear contact stiffness beyond a free gap, damping while in contact, never pulling).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopParams {
    /// Free compression travel of each air spring from the levelled height to its internal
    /// rubber bump stop, m.
    pub air_spring_bump_gap_m: f64,
    /// Free extension travel of each air spring to its rebound limit (restraint), m.
    pub air_spring_rebound_gap_m: f64,
    /// Contact stiffness of the bump and rebound stops, N/m.
    pub air_spring_stop_stiffness_n_per_m: f64,
    /// Free lateral travel of the bolster relative to the suspension beam, either way, m.
    pub lateral_gap_m: f64,
    /// Contact stiffness of the lateral stops, N/m.
    pub lateral_stop_stiffness_n_per_m: f64,
    /// Damping of every stop while in contact, N·s/m.
    pub stop_damping_n_s_per_m: f64,
}

impl StopParams {
    fn validate(&self, prefix: &str) -> Result<(), VehicleError> {
        for (name, value) in [
            ("air_spring_bump_gap_m", self.air_spring_bump_gap_m),
            ("air_spring_rebound_gap_m", self.air_spring_rebound_gap_m),
            ("air_spring_stop_stiffness_n_per_m", self.air_spring_stop_stiffness_n_per_m),
            ("lateral_gap_m", self.lateral_gap_m),
            ("lateral_stop_stiffness_n_per_m", self.lateral_stop_stiffness_n_per_m),
        ] {
            positive(&format!("{prefix}.stops.{name}"), value)?;
        }
        non_negative(&format!("{prefix}.stops.stop_damping_n_s_per_m"), self.stop_damping_n_s_per_m)
    }
}

/// A passenger load case (the AW0–AW3 convention of metro vehicle specifications).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoadCase {
    /// Empty car (tare).
    Aw0,
    /// Every seat taken.
    Aw1,
    /// Seated load plus the normal standing density.
    Aw2,
    /// Seated load plus the crush standing density.
    Aw3,
}

impl LoadCase {
    /// All four, lightest first.
    pub const ALL: [LoadCase; 4] = [LoadCase::Aw0, LoadCase::Aw1, LoadCase::Aw2, LoadCase::Aw3];

    /// `"AW0"` … `"AW3"`.
    pub fn name(self) -> &'static str {
        match self {
            LoadCase::Aw0 => "AW0",
            LoadCase::Aw1 => "AW1",
            LoadCase::Aw2 => "AW2",
            LoadCase::Aw3 => "AW3",
        }
    }
}

impl std::fmt::Display for LoadCase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for LoadCase {
    type Err = VehicleError;

    /// Parses `AW0` … `AW3` (any case).
    fn from_str(text: &str) -> Result<LoadCase, VehicleError> {
        LoadCase::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(text.trim()))
            .ok_or_else(|| VehicleError::UnknownLoadCase { name: text.to_owned() })
    }
}

/// The passengers: how many each load case carries, their mass and where they stand. They are
/// added to the car body as one rigid, uniformly distributed block (mass, centre of gravity and
/// inertia combined by the parallel-axis theorem); the air springs are levelled for the loaded
/// car (their preload carries its weight), so the car body sits at the design height in every
/// load case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadParams {
    /// The load case of runs built from this description.
    pub load_case: LoadCase,
    /// Mass of one passenger, kg.
    pub passenger_mass_kg: f64,
    /// Seats (every load case above AW0 fills them).
    pub seats: u32,
    /// Floor area available to standing passengers, m².
    pub standing_area_m2: f64,
    /// Standing passengers per m² at AW2.
    pub aw2_standing_per_m2: f64,
    /// Standing passengers per m² at AW3.
    pub aw3_standing_per_m2: f64,
    /// Centre of gravity of the passengers, car coordinates, m.
    pub cg_m: [f64; 3],
    /// Length, width and height of the uniform block the passengers fill (for their own
    /// inertia), m.
    pub extent_m: [f64; 3],
}

impl PayloadParams {
    /// Passengers carried in load case `case`.
    pub fn passengers(&self, case: LoadCase) -> f64 {
        let seated = f64::from(self.seats);
        match case {
            LoadCase::Aw0 => 0.0,
            LoadCase::Aw1 => seated,
            LoadCase::Aw2 => seated + self.aw2_standing_per_m2 * self.standing_area_m2,
            LoadCase::Aw3 => seated + self.aw3_standing_per_m2 * self.standing_area_m2,
        }
    }

    /// Passenger mass of load case `case`, kg.
    pub fn mass_kg(&self, case: LoadCase) -> f64 {
        self.passenger_mass_kg * self.passengers(case)
    }

    fn validate(&self) -> Result<(), VehicleError> {
        positive("payload.passenger_mass_kg", self.passenger_mass_kg)?;
        non_negative("payload.standing_area_m2", self.standing_area_m2)?;
        non_negative("payload.aw2_standing_per_m2", self.aw2_standing_per_m2)?;
        non_negative("payload.aw3_standing_per_m2", self.aw3_standing_per_m2)?;
        if self.aw3_standing_per_m2 < self.aw2_standing_per_m2 {
            return Err(invalid(
                "payload.aw3_standing_per_m2",
                self.aw3_standing_per_m2,
                "the crush load (AW3) may not be lighter than AW2",
            ));
        }
        for value in self.cg_m {
            finite("payload.cg_m", value)?;
        }
        for value in self.extent_m {
            positive("payload.extent_m", value)?;
        }
        Ok(())
    }
}

impl BodyParams {
    /// This body with a rigid block of `mass_kg` at `cg_m` whose own central inertia is
    /// `inertia_kg_m2` (principal, body axes) attached: combined mass, centre of gravity and
    /// inertia about the combined centre (parallel-axis theorem, I = Σ Iᵢ + mᵢ(|dᵢ|²E − dᵢdᵢᵀ)).
    pub fn with_added_mass(
        &self,
        mass_kg: f64,
        cg_m: [f64; 3],
        inertia_kg_m2: [f64; 3],
    ) -> BodyParams {
        if mass_kg <= 0.0 {
            return self.clone();
        }
        let total = self.mass_kg + mass_kg;
        let cg: [f64; 3] =
            std::array::from_fn(|k| (self.mass_kg * self.cg_m[k] + mass_kg * cg_m[k]) / total);
        let mut tensor = self.inertia_tensor_kg_m2();
        let added: [[f64; 3]; 3] = std::array::from_fn(|r| {
            std::array::from_fn(|c| if r == c { inertia_kg_m2[r] } else { 0.0 })
        });
        for (m, point, own) in [(self.mass_kg, self.cg_m, None), (mass_kg, cg_m, Some(added))] {
            let d: [f64; 3] = std::array::from_fn(|k| point[k] - cg[k]);
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            for r in 0..3 {
                for c in 0..3 {
                    let delta = if r == c { 1.0 } else { 0.0 };
                    let own_rc = own.map_or(0.0, |o| o[r][c]);
                    // The original body's own inertia is already in `tensor`.
                    tensor[r][c] += own_rc + m * (d2 * delta - d[r] * d[c]);
                }
            }
        }
        BodyParams {
            mass_kg: total,
            inertia_kg_m2: [tensor[0][0], tensor[1][1], tensor[2][2]],
            inertia_products_kg_m2: [-tensor[0][1], -tensor[0][2], -tensor[1][2]],
            cg_m: cg,
        }
    }
}

/// Inner dimensions of the box girder (the guideway the bogies run in), m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuidewayParams {
    /// Half the inner width: the side walls (guide and stable wheel surfaces) are at ±this y.
    pub wall_half_width_m: f64,
    /// Inner height above the running surface, m.
    pub inner_height_m: f64,
    /// Half the width of the slot in the bottom flange between the two running surfaces, m.
    pub slot_half_width_m: f64,
}

/// The physical vehicle: bodies, geometry, force elements, tyres, sensor points and guideway.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleParams {
    /// Car body (car coordinates).
    pub car_body: BodyParams,
    /// Floor sensor points.
    pub sensors: SensorParams,
    /// Traction controller holding the schedule.
    pub traction_control: TractionControlParams,
    /// One bogie's layout (shared by both bogies).
    pub bogie: BogieLayout,
    /// Front-bogie elastic elements and tyres.
    pub front: SuspensionParams,
    /// Rear-bogie elastic elements and tyres.
    pub rear: SuspensionParams,
    /// Box-girder dimensions.
    pub guideway: GuidewayParams,
    /// Passengers and the load case.
    pub payload: PayloadParams,
}

/// A track irregularity spectrum family (coefficients in `monorail-track`; docs/method.md §9.2).
/// Running surfaces use the family's vertical spectrum, side walls its alignment spectrum (the
/// power law has one spectrum for both).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum SpectrumFamily {
    /// German high-speed spectrum, low interference.
    GermanLowInterference,
    /// German high-speed spectrum, high interference.
    GermanHighInterference,
    /// US FRA class 4.
    #[serde(rename = "fra_class_4")]
    FraClass4,
    /// US FRA class 5.
    #[serde(rename = "fra_class_5")]
    FraClass5,
    /// US FRA class 6.
    #[serde(rename = "fra_class_6")]
    FraClass6,
    /// The paper's Eq. (19), G(Ω) = a/(Ωⁿ + βⁿ), one-sided, Ω in rad/m, G in m²/(rad/m).
    /// In TOML: `spectrum = { power_law = { a = 6.28e-7, beta_rad_per_m = 0.314, n = 2.0 } }`.
    PowerLaw {
        /// Roughness coefficient a, m²·(rad/m)^(n−1).
        a: f64,
        /// Corner wavenumber β, rad/m.
        beta_rad_per_m: f64,
        /// Exponent n.
        n: f64,
    },
}

/// How the right-hand profile of a pair of surfaces relates to the left-hand one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairCoherence {
    /// Independent random profiles (each rail its own seeded stream).
    Independent,
    /// Right = left: running surfaces move up and down together; side walls shift sideways
    /// together (pure alignment).
    InPhase,
    /// Right = −left: cross-level (roll) for running surfaces; gauge variation for side walls.
    AntiPhase,
    /// Side walls of one box girder: both share one alignment profile a(x) and differ by a
    /// gauge irregularity g(x) of its own, small spectrum (`wall_gauge_psd_scale` × the
    /// walls' alignment spectrum): left = a + g/2, right = a − g/2 (so the gauge varies by g). Side
    /// walls only.
    AlignmentAndGauge,
}

/// Track irregularity settings (paper Fig. 2, Eqs. 19–20; docs/method.md §9 and §1.5). Profile
/// values are surface displacements along +z (running surfaces) and +y (side walls).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IrregularityParams {
    /// Seed of the profile generator (each rail derives its own stream from it).
    pub seed: u64,
    /// Spectrum family.
    pub spectrum: SpectrumFamily,
    /// Factor on the running surfaces' vertical spectrum (on the PSD, i.e. the variance; 0
    /// switches them off).
    pub running_psd_scale: f64,
    /// Factor on the side walls' alignment spectrum (on the PSD; 0 switches them off).
    pub wall_psd_scale: f64,
    /// Relation of the right running surface to the left one.
    pub running_coherence: PairCoherence,
    /// Relation of the right side wall to the left one.
    pub wall_coherence: PairCoherence,
    /// With `wall_coherence = "alignment_and_gauge"`: factor on the walls' alignment spectrum
    /// (the family's × `wall_psd_scale`; on the PSD) that gives the gauge irregularity's
    /// spectrum, the difference left − right of the two walls (default 0: the walls move
    /// together; `wall_psd_scale = 0` switches both off).
    #[serde(default)]
    pub wall_gauge_psd_scale: f64,
    /// Shortest wavelength generated, m.
    pub wavelength_min_m: f64,
    /// Longest wavelength generated, m.
    pub wavelength_max_m: f64,
    /// Grid spacing of the sampled profiles, m.
    pub sample_spacing_m: f64,
    /// Length of one girder of the beam, m: the running surfaces have a joint every this
    /// distance (only used when `joint_step_m` > 0; default 25 m).
    #[serde(default = "default_joint_spacing_m")]
    pub joint_spacing_m: f64,
    /// Vertical step of the running surfaces at every girder joint, m: alternate girders sit
    /// this much higher, so each joint is a step up or down of this height (default 0: no
    /// joint steps).
    #[serde(default)]
    pub joint_step_m: f64,
    /// Length of the raised-cosine ramp that smooths each joint step, m (default 0.25 m, about
    /// a running tyre's contact length; it must span a few integration steps at the running
    /// speed).
    #[serde(default = "default_joint_ramp_m")]
    pub joint_ramp_m: f64,
}

fn default_joint_spacing_m() -> f64 {
    25.0
}

fn default_joint_ramp_m() -> f64 {
    0.25
}

/// Integration method of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum IntegratorChoice {
    /// Classical fixed-step Runge–Kutta 4.
    Rk4,
}

/// Lateral (axial) Fiala law (docs/method.md §3.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LateralLawChoice {
    /// Standard Fiala μF(1 − H³): slope C_α at zero slip.
    Fiala,
    /// The paper's Eq. (14) μF(1 − h²): slope (2/3)·C_α at zero slip.
    Paper,
}

/// Whether the cornering stiffness is constant or grows with the radial load (docs/method.md §3.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CorneringStiffnessChoice {
    /// C_α as given.
    Constant,
    /// C_α · F / F_static, with F_static the tyre's radial force at static equilibrium.
    LoadProportional,
}

/// Run options: constant speed on straight track from static equilibrium (docs/method.md §1.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Constant running speed V, m/s.
    pub speed_m_per_s: f64,
    /// Simulated duration including the transient, s.
    pub duration_s: f64,
    /// Initial part of the run that is simulated but not recorded, s.
    pub transient_s: f64,
    /// Fixed output rate, Hz (≥ 200).
    pub output_rate_hz: f64,
    /// Integration step, s (chosen by the step-convergence study in `docs/vehicle.md`).
    pub step_s: f64,
    /// Integration method.
    pub integrator: IntegratorChoice,
    /// Guide/stable-wheel axial (= vertical) slip forces on; `false` reproduces the
    /// "horizontal spring" simplification.
    pub guide_slip_forces: bool,
    /// Lateral Fiala law.
    pub lateral_law: LateralLawChoice,
    /// Constant or load-proportional cornering stiffness.
    pub cornering_stiffness: CorneringStiffnessChoice,
    /// Divergence limit on the car body's roll angle, rad.
    pub max_car_body_roll_rad: f64,
    /// Divergence limit on the car body's lateral displacement, m.
    pub max_car_body_lateral_m: f64,
    /// Linear tyres: every Fiala contact replaced by its linearisation at the static
    /// equilibrium (for cross-checks with other codes; docs/validation.md). Off by default,
    /// and then not written.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub linear_tyres: bool,
}

/// A complete vehicle description file: vehicle, irregularity and run options.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleDescription {
    /// The physical vehicle.
    pub vehicle: VehicleParams,
    /// Track irregularity.
    pub irregularity: IrregularityParams,
    /// Run options.
    pub run: RunConfig,
}

/// The on-disk layout: all tables at top level, unknown fields rejected.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DescriptionFile {
    car_body: BodyParams,
    sensors: SensorParams,
    traction_control: TractionControlParams,
    bogie: BogieLayout,
    front: SuspensionParams,
    rear: SuspensionParams,
    guideway: GuidewayParams,
    payload: PayloadParams,
    irregularity: IrregularityParams,
    run: RunConfig,
}

impl VehicleDescription {
    /// Parses and validates a TOML description. Errors name the line and field.
    pub fn from_toml_str(text: &str) -> Result<VehicleDescription, VehicleError> {
        let file: DescriptionFile =
            toml::from_str(text).map_err(|err| parse_error("vehicle description", text, &err))?;
        let description = VehicleDescription {
            vehicle: VehicleParams {
                car_body: file.car_body,
                sensors: file.sensors,
                traction_control: file.traction_control,
                bogie: file.bogie,
                front: file.front,
                rear: file.rear,
                guideway: file.guideway,
                payload: file.payload,
            },
            irregularity: file.irregularity,
            run: file.run,
        };
        description.validate()?;
        Ok(description)
    }

    /// Writes the description as TOML (without the source comments of the fixture).
    pub fn to_toml_string(&self) -> String {
        let v = &self.vehicle;
        let file = DescriptionFile {
            car_body: v.car_body.clone(),
            sensors: v.sensors.clone(),
            traction_control: v.traction_control.clone(),
            bogie: v.bogie.clone(),
            front: v.front.clone(),
            rear: v.rear.clone(),
            guideway: v.guideway.clone(),
            payload: v.payload.clone(),
            irregularity: self.irregularity.clone(),
            run: self.run.clone(),
        };
        toml::to_string(&file).expect("invariant: plain numeric tables always serialise")
    }

    /// The default SAFEGE vehicle (AW0, 60 km/h) of `data/vehicle.toml`, compiled in.
    pub fn safege_default() -> VehicleDescription {
        VehicleDescription::from_toml_str(SAFEGE_DEFAULT_TOML)
            .expect("invariant: the compiled-in data/vehicle.toml is valid (tested)")
    }

    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), VehicleError> {
        self.vehicle.validate()?;
        self.irregularity.validate()?;
        self.run.validate()
    }
}

impl VehicleParams {
    /// The default SAFEGE vehicle (AW0) of `data/vehicle.toml`, compiled in.
    pub fn safege_default() -> VehicleParams {
        VehicleDescription::safege_default().vehicle
    }

    /// The suspension of one bogie.
    pub fn suspension(&self, bogie: crate::BogiePosition) -> &SuspensionParams {
        match bogie {
            crate::BogiePosition::Front => &self.front,
            crate::BogiePosition::Rear => &self.rear,
        }
    }

    /// Mutable access to the suspension of one bogie.
    pub(crate) fn suspension_mut(&mut self, bogie: crate::BogiePosition) -> &mut SuspensionParams {
        match bogie {
            crate::BogiePosition::Front => &mut self.front,
            crate::BogiePosition::Rear => &mut self.rear,
        }
    }

    /// Total mass of the empty vehicle (car body, 2 bolsters, 2 suspension beams, 2 frames,
    /// 4 gearbox units), kg.
    pub fn total_mass_kg(&self) -> f64 {
        let b = &self.bogie;
        self.car_body.mass_kg
            + 2.0
                * (b.frame.mass_kg
                    + 2.0 * b.gearbox.mass_kg
                    + b.suspension_beam.mass_kg
                    + b.bolster.mass_kg)
    }

    /// The car body with the passengers of the payload's load case (AW0: the car body itself).
    pub fn loaded_car_body(&self) -> BodyParams {
        let p = &self.payload;
        let m = p.mass_kg(p.load_case);
        let [l, w, h] = p.extent_m;
        let inertia =
            [m * (w * w + h * h) / 12.0, m * (l * l + h * h) / 12.0, m * (l * l + w * w) / 12.0];
        self.car_body.with_added_mass(m, p.cg_m, inertia)
    }

    /// Total mass of the vehicle in the payload's load case (empty mass plus passengers), kg.
    pub fn loaded_mass_kg(&self) -> f64 {
        self.total_mass_kg() + self.payload.mass_kg(self.payload.load_case)
    }

    /// Checks every physical field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), VehicleError> {
        validate_body("car_body", &self.car_body)?;
        for (name, point) in [
            ("sensors.front_m", self.sensors.front_m),
            ("sensors.centre_m", self.sensors.centre_m),
            ("sensors.rear_m", self.sensors.rear_m),
        ] {
            for value in point {
                finite(name, value)?;
            }
        }
        positive("traction_control.stiffness_n_per_m", self.traction_control.stiffness_n_per_m)?;
        non_negative(
            "traction_control.damping_n_s_per_m",
            self.traction_control.damping_n_s_per_m,
        )?;
        self.guideway.validate()?;
        self.payload.validate()?;
        let b = &self.bogie;
        positive("bogie.centre_distance_m", b.centre_distance_m)?;
        validate_body("bogie.frame", &b.frame)?;
        validate_body("bogie.gearbox", &b.gearbox)?;
        validate_body("bogie.suspension_beam", &b.suspension_beam)?;
        validate_body("bogie.bolster", &b.bolster)?;
        b.geometry.validate(&self.guideway)?;
        if b.gearbox.cg_m[0] <= 0.0 {
            return Err(invalid(
                "bogie.gearbox.cg_m",
                b.gearbox.cg_m[0],
                "x must be positive (the front gearbox; the rear one is its mirror)",
            ));
        }
        if b.suspension_beam.cg_m[1] != 0.0 {
            return Err(invalid(
                "bogie.suspension_beam.cg_m",
                b.suspension_beam.cg_m[1],
                "y must be 0 (one beam per bogie spans both air springs, on the centreline)",
            ));
        }
        for (prefix, suspension) in [("front", &self.front), ("rear", &self.rear)] {
            suspension.validate(prefix, self)?;
        }
        Ok(())
    }
}

impl BogieGeometry {
    fn validate(&self, guideway: &GuidewayParams) -> Result<(), VehicleError> {
        let fields = [
            ("bogie.geometry.gearbox_bushing_y_m", self.gearbox_bushing_y_m),
            ("bogie.geometry.driving_wheel_y_m", self.driving_wheel_y_m),
            ("bogie.geometry.guide_wheel_x_m", self.guide_wheel_x_m),
            ("bogie.geometry.guide_wheel_z_m", self.guide_wheel_z_m),
            ("bogie.geometry.stable_wheel_x_m", self.stable_wheel_x_m),
            ("bogie.geometry.stable_wheel_z_m", self.stable_wheel_z_m),
            ("bogie.geometry.air_spring_y_m", self.air_spring_y_m),
            ("bogie.geometry.traction_rod_y_m", self.traction_rod_y_m),
            ("bogie.geometry.traction_rod_length_m", self.traction_rod_length_m),
        ];
        for (name, value) in fields {
            positive(name, value)?;
        }
        for (name, value) in [
            ("bogie.geometry.pendulum_pin_z_m", self.pendulum_pin_z_m),
            ("bogie.geometry.air_spring_z_m", self.air_spring_z_m),
            ("bogie.geometry.bolster_mount_z_m", self.bolster_mount_z_m),
            ("bogie.geometry.traction_rod_z_m", self.traction_rod_z_m),
        ] {
            finite(name, value)?;
        }
        if self.pendulum_pin_z_m < 0.0 || self.pendulum_pin_z_m > guideway.inner_height_m {
            return Err(invalid(
                "bogie.geometry.pendulum_pin_z_m",
                self.pendulum_pin_z_m,
                "the pendulum pin must lie inside the box girder (0 ≤ z ≤ inner height)",
            ));
        }
        if self.air_spring_z_m >= 0.0 {
            return Err(invalid(
                "bogie.geometry.air_spring_z_m",
                self.air_spring_z_m,
                "the air springs must lie below the box girder (z < 0)",
            ));
        }
        Ok(())
    }
}

impl GuidewayParams {
    fn validate(&self) -> Result<(), VehicleError> {
        positive("guideway.wall_half_width_m", self.wall_half_width_m)?;
        positive("guideway.inner_height_m", self.inner_height_m)?;
        positive("guideway.slot_half_width_m", self.slot_half_width_m)?;
        if self.slot_half_width_m >= self.wall_half_width_m {
            return Err(invalid(
                "guideway.slot_half_width_m",
                self.slot_half_width_m,
                "the slot must be narrower than the box (slot half width < wall half width)",
            ));
        }
        Ok(())
    }
}

impl SuspensionParams {
    fn validate(&self, prefix: &str, vehicle: &VehicleParams) -> Result<(), VehicleError> {
        validate_bushing(&format!("{prefix}.gearbox_bushing"), &self.gearbox_bushing)?;
        validate_bushing(&format!("{prefix}.pendulum_pin"), &self.pendulum_pin)?;
        validate_bushing(&format!("{prefix}.bolster_mount"), &self.bolster_mount)?;
        self.stops.validate(prefix)?;
        let a = &self.air_spring;
        for (name, value) in [
            ("kx_n_per_m", a.kx_n_per_m),
            ("ky_n_per_m", a.ky_n_per_m),
            ("kz_n_per_m", a.kz_n_per_m),
        ] {
            positive(&format!("{prefix}.air_spring.{name}"), value)?;
        }
        for (name, value) in [
            ("cx_n_s_per_m", a.cx_n_s_per_m),
            ("cy_n_s_per_m", a.cy_n_s_per_m),
            ("cz_n_s_per_m", a.cz_n_s_per_m),
        ] {
            non_negative(&format!("{prefix}.air_spring.{name}"), value)?;
        }
        positive(&format!("{prefix}.traction_rod.k_n_per_m"), self.traction_rod.k_n_per_m)?;
        non_negative(&format!("{prefix}.traction_rod.c_n_s_per_m"), self.traction_rod.c_n_s_per_m)?;

        let geometry = &vehicle.bogie.geometry;
        let guideway = &vehicle.guideway;
        // Driving wheels: on the gearbox axle, on the running surface between slot and wall,
        // with positive deflection at the nominal pose.
        let driving = format!("{prefix}.driving_wheel");
        validate_tyre(&driving, &self.driving_wheel)?;
        if let Some(preload) = self.driving_wheel.preload_n {
            return Err(invalid(
                &format!("{driving}.preload_n"),
                preload,
                "driving wheels carry the vehicle's weight and take no preload",
            ));
        }
        let tyre = &self.driving_wheel;
        let half_width = 0.5 * tyre.width_m;
        let inner_edge = geometry.driving_wheel_y_m - half_width;
        let outer_edge = geometry.driving_wheel_y_m + half_width;
        if inner_edge < guideway.slot_half_width_m || outer_edge > guideway.wall_half_width_m {
            return Err(VehicleError::TyreNotTouching {
                tyre: driving,
                reason: format!(
                    "its tread spans |y| = {inner_edge:.4}..{outer_edge:.4} m but the running \
                     surface spans {:.4}..{:.4} m",
                    guideway.slot_half_width_m, guideway.wall_half_width_m
                ),
            });
        }
        let deflection = tyre.radius_m - vehicle.bogie.gearbox.cg_m[2];
        if deflection <= 0.0 || deflection >= tyre.radius_m {
            return Err(VehicleError::TyreNotTouching {
                tyre: driving,
                reason: format!(
                    "axle height {:.4} m and radius {:.4} m give a nominal deflection of \
                     {deflection:.4} m (must be between 0 and the radius)",
                    vehicle.bogie.gearbox.cg_m[2], tyre.radius_m
                ),
            });
        }
        // Guide and stable wheels: preloaded against the side walls, within the wall's height.
        for (group, tyre, z) in [
            ("guide_wheel", &self.guide_wheel, geometry.guide_wheel_z_m),
            ("stable_wheel", &self.stable_wheel, geometry.stable_wheel_z_m),
        ] {
            let name = format!("{prefix}.{group}");
            validate_tyre(&name, tyre)?;
            let Some(preload) = tyre.preload_n else {
                return Err(VehicleError::TyreNotTouching {
                    tyre: name,
                    reason: "no preload_n given: a side-wall wheel must be preloaded".to_owned(),
                });
            };
            if !preload.is_finite() || preload <= 0.0 {
                return Err(VehicleError::TyreNotTouching {
                    tyre: name,
                    reason: format!("preload {preload} N: must be positive to touch the wall"),
                });
            }
            let deflection = preload / tyre.kr_n_per_m;
            if deflection >= tyre.radius_m {
                return Err(invalid(
                    &format!("{name}.preload_n"),
                    preload,
                    "preload / kr exceeds the wheel radius",
                ));
            }
            let half_width = 0.5 * tyre.width_m;
            if z - half_width < 0.0 || z + half_width > guideway.inner_height_m {
                return Err(VehicleError::TyreNotTouching {
                    tyre: name,
                    reason: format!(
                        "its tread spans z = {:.4}..{:.4} m, outside the side wall \
                         (0..{:.4} m)",
                        z - half_width,
                        z + half_width,
                        guideway.inner_height_m
                    ),
                });
            }
            if guideway.wall_half_width_m - tyre.radius_m <= 0.0 {
                return Err(invalid(
                    &format!("{name}.radius_m"),
                    tyre.radius_m,
                    "the wheel is wider than half the box",
                ));
            }
        }
        Ok(())
    }
}

impl IrregularityParams {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), VehicleError> {
        if let SpectrumFamily::PowerLaw { a, beta_rad_per_m, n } = self.spectrum {
            positive("irregularity.spectrum.power_law.a", a)?;
            positive("irregularity.spectrum.power_law.beta_rad_per_m", beta_rad_per_m)?;
            positive("irregularity.spectrum.power_law.n", n)?;
        }
        non_negative("irregularity.running_psd_scale", self.running_psd_scale)?;
        non_negative("irregularity.wall_psd_scale", self.wall_psd_scale)?;
        non_negative("irregularity.wall_gauge_psd_scale", self.wall_gauge_psd_scale)?;
        if self.running_coherence == PairCoherence::AlignmentAndGauge {
            return Err(invalid(
                "irregularity.running_coherence",
                f64::NAN,
                "alignment_and_gauge applies to the side walls only",
            ));
        }
        positive("irregularity.wavelength_min_m", self.wavelength_min_m)?;
        positive("irregularity.wavelength_max_m", self.wavelength_max_m)?;
        positive("irregularity.sample_spacing_m", self.sample_spacing_m)?;
        if self.wavelength_min_m >= self.wavelength_max_m {
            return Err(invalid(
                "irregularity.wavelength_min_m",
                self.wavelength_min_m,
                "must be smaller than wavelength_max_m",
            ));
        }
        if self.sample_spacing_m > 0.25 * self.wavelength_min_m {
            return Err(invalid(
                "irregularity.sample_spacing_m",
                self.sample_spacing_m,
                "must be at most a quarter of wavelength_min_m (4 samples per shortest wave)",
            ));
        }
        positive("irregularity.joint_spacing_m", self.joint_spacing_m)?;
        non_negative("irregularity.joint_step_m", self.joint_step_m)?;
        positive("irregularity.joint_ramp_m", self.joint_ramp_m)?;
        if self.joint_ramp_m >= self.joint_spacing_m {
            return Err(invalid(
                "irregularity.joint_ramp_m",
                self.joint_ramp_m,
                "must be shorter than joint_spacing_m",
            ));
        }
        Ok(())
    }
}

/// Lowest output rate accepted, Hz (required: fixed-rate output at ≥ 200 Hz, well above twice
/// the 40 Hz upper limit of the Sperling band).
pub const MIN_OUTPUT_RATE_HZ: f64 = 200.0;

impl RunConfig {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), VehicleError> {
        positive("run.speed_m_per_s", self.speed_m_per_s)?;
        positive("run.duration_s", self.duration_s)?;
        non_negative("run.transient_s", self.transient_s)?;
        if self.transient_s >= self.duration_s {
            return Err(invalid(
                "run.transient_s",
                self.transient_s,
                "must be shorter than duration_s",
            ));
        }
        positive("run.output_rate_hz", self.output_rate_hz)?;
        if self.output_rate_hz < MIN_OUTPUT_RATE_HZ {
            return Err(invalid(
                "run.output_rate_hz",
                self.output_rate_hz,
                "must be at least 200 Hz",
            ));
        }
        positive("run.step_s", self.step_s)?;
        if self.step_s > 1.0 / self.output_rate_hz {
            return Err(invalid(
                "run.step_s",
                self.step_s,
                "must not exceed the output period 1 / output_rate_hz",
            ));
        }
        positive("run.max_car_body_roll_rad", self.max_car_body_roll_rad)?;
        positive("run.max_car_body_lateral_m", self.max_car_body_lateral_m)?;
        Ok(())
    }
}

fn validate_body(prefix: &str, body: &BodyParams) -> Result<(), VehicleError> {
    positive(&format!("{prefix}.mass_kg"), body.mass_kg)?;
    for value in body.cg_m {
        finite(&format!("{prefix}.cg_m"), value)?;
    }
    for value in body.inertia_kg_m2.iter().chain(&body.inertia_products_kg_m2) {
        finite(&format!("{prefix}.inertia_kg_m2"), *value)?;
    }
    let field = format!("{prefix}.inertia_kg_m2");
    let tensor = body.inertia_tensor_kg_m2();
    // Sylvester's criterion: all leading principal minors positive.
    let minor1 = tensor[0][0];
    let minor2 = tensor[0][0] * tensor[1][1] - tensor[0][1] * tensor[1][0];
    let minor3 = determinant3(&tensor);
    if minor1 <= 0.0 || minor2 <= 0.0 || minor3 <= 0.0 {
        return Err(VehicleError::NonPhysicalInertia {
            body: field,
            reason: "the tensor is not positive definite",
        });
    }
    // A real mass distribution satisfies the triangle inequalities of the principal moments;
    // with products present, check the diagonal (a necessary condition in any axes).
    let [ixx, iyy, izz] = body.inertia_kg_m2;
    let slack = 1e-9 * (ixx + iyy + izz);
    if ixx + iyy < izz - slack || iyy + izz < ixx - slack || izz + ixx < iyy - slack {
        return Err(VehicleError::NonPhysicalInertia {
            body: field,
            reason: "the moments violate the triangle inequality (I_a + I_b ≥ I_c)",
        });
    }
    Ok(())
}

fn determinant3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

fn validate_bushing(prefix: &str, bushing: &BushingParams) -> Result<(), VehicleError> {
    let stiffnesses = [
        ("kx_n_per_m", bushing.kx_n_per_m),
        ("ky_n_per_m", bushing.ky_n_per_m),
        ("kz_n_per_m", bushing.kz_n_per_m),
    ];
    for (name, value) in stiffnesses {
        positive(&format!("{prefix}.{name}"), value)?;
    }
    let others = [
        ("cx_n_s_per_m", bushing.cx_n_s_per_m),
        ("cy_n_s_per_m", bushing.cy_n_s_per_m),
        ("cz_n_s_per_m", bushing.cz_n_s_per_m),
        ("k_roll_n_m_per_rad", bushing.k_roll_n_m_per_rad),
        ("k_pitch_n_m_per_rad", bushing.k_pitch_n_m_per_rad),
        ("k_yaw_n_m_per_rad", bushing.k_yaw_n_m_per_rad),
        ("c_roll_n_m_s_per_rad", bushing.c_roll_n_m_s_per_rad),
        ("c_pitch_n_m_s_per_rad", bushing.c_pitch_n_m_s_per_rad),
        ("c_yaw_n_m_s_per_rad", bushing.c_yaw_n_m_s_per_rad),
    ];
    for (name, value) in others {
        non_negative(&format!("{prefix}.{name}"), value)?;
    }
    Ok(())
}

fn validate_tyre(prefix: &str, tyre: &TyreParams) -> Result<(), VehicleError> {
    for (name, value) in [
        ("radius_m", tyre.radius_m),
        ("width_m", tyre.width_m),
        ("kr_n_per_m", tyre.kr_n_per_m),
        ("c_alpha_n_per_rad", tyre.c_alpha_n_per_rad),
        ("c_slip_n", tyre.c_slip_n),
        ("mu_static", tyre.mu_static),
        ("mu_dynamic", tyre.mu_dynamic),
        ("spin_inertia_kg_m2", tyre.spin_inertia_kg_m2),
        ("rated_load_n", tyre.rated_load_n),
        ("max_deflection_m", tyre.max_deflection_m),
    ] {
        positive(&format!("{prefix}.{name}"), value)?;
    }
    non_negative(&format!("{prefix}.cr_n_s_per_m"), tyre.cr_n_s_per_m)?;
    non_negative(&format!("{prefix}.runout_m"), tyre.runout_m)?;
    if tyre.runout_m >= tyre.max_deflection_m {
        return Err(invalid(
            &format!("{prefix}.runout_m"),
            tyre.runout_m,
            "must be smaller than max_deflection_m",
        ));
    }
    if !(tyre.rolling_resistance.is_finite() && (0.0..0.1).contains(&tyre.rolling_resistance)) {
        return Err(invalid(
            &format!("{prefix}.rolling_resistance"),
            tyre.rolling_resistance,
            "must be in [0, 0.1) (pneumatic tyres on a hard surface: about 0.01)",
        ));
    }
    if tyre.mu_dynamic > tyre.mu_static {
        return Err(invalid(
            &format!("{prefix}.mu_dynamic"),
            tyre.mu_dynamic,
            "dynamic friction may not exceed static friction (μ1 ≤ μ0, Eq. 11)",
        ));
    }
    Ok(())
}

pub(crate) fn invalid(field: &str, value: f64, reason: &'static str) -> VehicleError {
    VehicleError::InvalidField { field: field.to_owned(), value, reason }
}

fn finite(field: &str, value: f64) -> Result<(), VehicleError> {
    if value.is_finite() { Ok(()) } else { Err(invalid(field, value, "must be finite")) }
}

fn positive(field: &str, value: f64) -> Result<(), VehicleError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, "must be positive and finite"))
    }
}

fn non_negative(field: &str, value: f64) -> Result<(), VehicleError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, "must be non-negative and finite"))
    }
}

/// Converts a TOML error into [`VehicleError::Parse`] with a 1-based line and column.
pub(crate) fn parse_error(
    source_name: &'static str,
    text: &str,
    err: &toml::de::Error,
) -> VehicleError {
    let (line, column) = match err.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |s| s.chars().count()) + 1;
            (line, column)
        }
        None => (0, 0),
    };
    VehicleError::Parse { source_name, line, column, message: err.message().trim().to_owned() }
}
