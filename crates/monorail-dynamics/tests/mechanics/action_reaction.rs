//! proptest: for random poses and velocities, the element loads on all bodies (ground
//! included) sum to zero force and zero moment about a common point.

use monorail_dynamics::{
    AirSpringParams, BodyId, BodyLoad, BodyParams, BumpStopParams, BushingParams, ElementInput,
    MarkerId, MultibodySystem, SpringDamperParams, SystemBuilder, TractionRodParams, UserElement,
    Wrench,
};
use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;

/// A user element with an arbitrary velocity-dependent force applied at a point that is
/// neither marker, plus a couple: exercises the assembly of user wrenches.
struct Drag {
    markers: [MarkerId; 2],
}

impl UserElement for Drag {
    fn markers(&self) -> [MarkerId; 2] {
        self.markers
    }

    fn evaluate(&self, input: &ElementInput<'_>, _extra: &mut [f64]) -> Wrench {
        let (i, j) = (input.marker_i, input.marker_j);
        let relative = j.velocity_m_per_s - i.velocity_m_per_s;
        Wrench {
            force_n: -300.0 * relative + 50.0 * (j.position_m - i.position_m).cross(&relative),
            moment_nm: 20.0 * (i.rotation.column(0).cross(&j.rotation.column(1))),
            point_m: 0.3 * i.position_m + 0.7 * j.position_m + Vector3::new(0.1, -0.2, 0.05),
        }
    }
}

fn two_bodies_all_elements() -> (MultibodySystem<Drag>, [BodyId; 2]) {
    let mut b = SystemBuilder::<Drag>::new();
    let q = |x: f64, y: f64, z: f64| UnitQuaternion::from_scaled_axis(Vector3::new(x, y, z));
    let b0 = b
        .add_body(BodyParams::new("b0", 120.0, [8.0, 9.0, 10.0], Vector3::new(0.0, 0.0, 1.0)))
        .unwrap();
    let b1 = b
        .add_body(BodyParams::new("b1", 40.0, [2.0, 3.0, 4.0], Vector3::new(1.0, 0.0, 1.5)))
        .unwrap();
    let mut m = |body, name: &str, p: [f64; 3], o| {
        b.add_marker_at(body, name, Vector3::from(p), o).unwrap()
    };
    let g0 = m(BodyId::GROUND, "g0", [0.0, 0.0, 0.5], q(0.1, 0.0, 0.2));
    let g1 = m(BodyId::GROUND, "g1", [1.0, 0.5, 1.0], UnitQuaternion::identity());
    let a0 = m(b0, "a0", [0.2, 0.1, 0.7], q(0.1, 0.0, 0.2));
    let a1 = m(b0, "a1", [0.5, -0.1, 1.2], q(-0.2, 0.3, 0.0));
    let a2 = m(b0, "a2", [-0.3, 0.2, 1.1], UnitQuaternion::identity());
    let c0 = m(b1, "c0", [0.6, 0.0, 1.3], q(-0.2, 0.3, 0.0));
    let c1 = m(b1, "c1", [1.2, 0.4, 1.6], UnitQuaternion::identity());
    let c2 = m(b1, "c2", [0.9, -0.3, 1.4], q(0.0, 0.0, 0.7));
    let mut bushing = BushingParams::linear(
        [1e5, 2e5, 3e5],
        [1e3, 2e3, 3e3],
        [1e4, 2e4, 3e4],
        [100.0, 200.0, 300.0],
    );
    bushing.preload_force_n = Vector3::new(10.0, 20.0, 3000.0);
    bushing.preload_moment_nm = Vector3::new(5.0, -5.0, 1.0);
    b.add_bushing("bushing", g0, a0, bushing.clone()).unwrap();
    b.add_bushing("bushing01", a1, c0, bushing).unwrap();
    b.add_air_spring(
        "air",
        a2,
        c2,
        AirSpringParams {
            stiffness_n_per_m: [1e4.into(), 2e4.into(), 5e4.into()],
            damping_n_s_per_m: [100.0, 200.0, 500.0],
            rotational_stiffness_nm_per_rad: [100.0, 100.0, 50.0],
            preload_force_n: Vector3::new(0.0, 0.0, 1500.0),
        },
    )
    .unwrap();
    b.add_spring_damper(
        "spring",
        g1,
        c1,
        SpringDamperParams {
            free_length_m: 0.4,
            stiffness_n_per_m: 2e4.into(),
            damping_n_s_per_m: 300.0,
            preload_n: -100.0,
        },
    )
    .unwrap();
    b.add_traction_rod(
        "rod",
        a0,
        c1,
        TractionRodParams {
            axial_stiffness_n_per_m: 5e5.into(),
            axial_damping_n_s_per_m: 2e3,
            free_length_m: None,
        },
    )
    .unwrap();
    // Gap 0: in contact for about half of the random poses.
    b.add_bump_stop(
        "stop",
        a1,
        c2,
        BumpStopParams {
            axis: Vector3::new(1.0, 0.2, 0.1),
            gap_m: 0.0,
            stiffness_n_per_m: 1e6.into(),
            damping_n_s_per_m: 1e3,
        },
    )
    .unwrap();
    b.add_user_element("drag", Drag { markers: [a2, c1] }).unwrap();
    b.add_user_element("drag_ground", Drag { markers: [g1, a1] }).unwrap();
    (b.build().unwrap(), [b0, b1])
}

fn vec3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-range..range).prop_map(Vector3::from)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn element_loads_sum_to_zero_about_a_common_point(
        offsets in prop::array::uniform2(vec3(0.3)),
        rotations in prop::array::uniform2(vec3(2.0)),
        velocities in prop::array::uniform2(vec3(3.0)),
        spins in prop::array::uniform2(vec3(5.0)),
        reference in vec3(10.0),
    ) {
        let (mut system, bodies) = two_bodies_all_elements();
        let mut y = system.initial_state();
        for (k, &body) in bodies.iter().enumerate() {
            let (position, orientation) = system.body_pose(&y, body);
            let turn = UnitQuaternion::from_scaled_axis(rotations[k]);
            system.set_body_pose(&mut y, body, position + offsets[k], turn * orientation);
            system.set_body_velocity(&mut y, body, velocities[k], spins[k]);
        }
        let mut loads = vec![BodyLoad::ZERO; 3];
        system.body_loads_into(0.0, &y, &mut loads).unwrap();
        // Slot 0 is the ground (moment about the origin), slot k + 1 body k (about its CoM).
        let mut force = loads[0].force_n;
        let mut moment = loads[0].moment_nm - reference.cross(&loads[0].force_n);
        let mut scale = loads[0].force_n.norm() * (1.0 + reference.norm()) + loads[0].moment_nm.norm();
        for (k, &body) in bodies.iter().enumerate() {
            let (centre, _) = system.body_pose(&y, body);
            let load = loads[k + 1];
            force += load.force_n;
            moment += load.moment_nm + (centre - reference).cross(&load.force_n);
            scale += load.force_n.norm() * (1.0 + (centre - reference).norm()) + load.moment_nm.norm();
        }
        prop_assert!(scale > 1.0, "the elements must be loaded");
        // Only round-off remains: a few ulps of the largest term per element.
        prop_assert!(force.norm() <= 1e-12 * scale, "net force {force} (scale {scale})");
        prop_assert!(moment.norm() <= 1e-12 * scale, "net moment {moment} (scale {scale})");
    }
}
