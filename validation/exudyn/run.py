"""Builds the monorail vehicle in Exudyn from the neutral export and compares its modes.

Usage: .venv/bin/python run.py MODEL_JSON OUT_DIR   (run.sh makes MODEL_JSON with
`cargo xtask export` and calls this).

The model (docs/validation.md):
- every body is an Exudyn ObjectRigidBody on a NodeRigidBodyRxyz (Tait-Bryan angles; the
  equilibrium is far from their singularity) whose reference coordinates are the exported
  equilibrium pose, with gravity as a LoadMassProportional;
- every wheel spin is one coordinate of a NodeGenericODE2 (the spin angle; its rate is the
  exported spin state), with the wheel's spin inertia as its mass;
- the force elements are one ObjectGenericODE2 whose force user function evaluates the
  exported force laws (bushings, air springs, traction rods, bump stops, the linearised tyres)
  from the nodes' coordinates. Exudyn's own spring-damper connectors measure deflections in
  other axes and apply the reaction at the other marker (see docs/validation.md), so the
  laws are written out here from their exported description, and Exudyn supplies the
  rigid-body equations, the numerical linearisation and the eigenvalue solver.

Time domain: the exported free response (a velocity kick) and the rail-excited responses (a
prescribed profile on one surface, in the same closed form as ours, entering each linearised
tyre through its exported rail Jacobian) are integrated with RK44 at our step.

Writes OUT_DIR/modes.json (every oscillatory mode, the car-body modes and the time responses)
and OUT_DIR/report.md (the comparison with our results from the export).
"""

import json
import math
import sys
import time

import numpy as np
import exudyn as exu
import exudyn.rigidBodyUtilities as rbu
import exudyn.solver as solver
from exudyn.itemInterface import (
    LoadMassProportional,
    MarkerBodyMass,
    NodeGenericODE2,
    NodeRigidBodyRxyz,
    ObjectGenericODE2,
    ObjectRigidBody,
)
from scipy.spatial.transform import Rotation

FREQUENCY_TOLERANCE = 0.005  # relative, the stated target
DAMPING_TOLERANCE = 0.02  # relative, the stated target


def quat_to_matrix(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat(r):
    """Unit quaternion (w, x, y, z) of a rotation matrix, w >= 0."""
    x, y, z, w = Rotation.from_matrix(r).as_quat()
    q = np.array([w, x, y, z])
    return q if w >= 0 else -q


def characteristic(c, x):
    if "linear" in c:
        return c["linear"] * x
    xs, fs = np.array(c["table"]["x"]), np.array(c["table"]["f"])
    if x <= xs[0]:
        return fs[0] + (fs[1] - fs[0]) / (xs[1] - xs[0]) * (x - xs[0])
    if x >= xs[-1]:
        return fs[-1] + (fs[-1] - fs[-2]) / (xs[-1] - xs[-2]) * (x - xs[-1])
    return float(np.interp(x, xs, fs))


class Vehicle:
    """The exported model in Exudyn."""

    def __init__(self, model, kick=None, connector_semantics=False):
        """kick: optional (body name, velocity, angular velocity) of initial rates (ground axes).
        connector_semantics: evaluate the bushings' and air springs' translational part as
        Exudyn's CartesianSpringDamper does (deflection and force in ground axes, each body's
        force at its own marker), to measure what that difference does to the modes."""
        self.model = model
        self.connector_semantics = connector_semantics
        self.names = [b["name"] for b in model["bodies"]]
        self.index = {n: k for k, n in enumerate(self.names)}
        self.n_bodies = len(self.names)
        self.n_spins = len(model["tyres"])
        self.sc = exu.SystemContainer()
        self.mbs = self.sc.AddSystem()
        mbs = self.mbs
        gravity = model["gravity_m_per_s2"]
        self.reference = []
        self.nodes = []
        for b in model["bodies"]:
            rot = np.array(b["rotation"])
            angles = rbu.RotationMatrix2RotXYZ(rot)
            ref = list(b["position_m"]) + list(angles)
            self.reference.append(np.array(ref))
            rates = [0.0] * 6
            if kick is not None and kick[0] == b["name"]:
                g = rbu.RotXYZ2G(angles)
                rates = list(kick[1]) + list(np.linalg.solve(g, np.array(kick[2])))
            node = mbs.AddNode(NodeRigidBodyRxyz(referenceCoordinates=ref, initialVelocities=rates))
            j = np.array(b["inertia_kg_m2"])
            body = mbs.AddObject(
                ObjectRigidBody(
                    mass=b["mass_kg"],
                    inertia=[j[0, 0], j[1, 1], j[2, 2], j[1, 2], j[0, 2], j[0, 1]],
                    nodeNumber=node,
                )
            )
            marker = mbs.AddMarker(MarkerBodyMass(bodyNumber=body))
            mbs.AddLoad(LoadMassProportional(markerNumber=marker, loadVector=gravity))
            self.nodes.append(node)
        tyres = model["tyres"]
        self.spin0 = np.array([t["spin_rad_per_s"] for t in tyres])
        spin_node = mbs.AddNode(
            NodeGenericODE2(
                numberOfODE2Coordinates=self.n_spins,
                referenceCoordinates=[0.0] * self.n_spins,
                initialCoordinates=[0.0] * self.n_spins,
                initialCoordinates_t=list(self.spin0),
            )
        )
        self.spin_inertia = np.array([t["spin_inertia_kg_m2"] for t in tyres])
        n = 6 * self.n_bodies + self.n_spins
        mass = np.zeros((n, n))
        mass[6 * self.n_bodies :, 6 * self.n_bodies :] = np.diag(self.spin_inertia)
        self.evaluations = 0
        mbs.AddObject(
            ObjectGenericODE2(
                nodeNumbers=self.nodes + [spin_node],
                massMatrix=mass,
                stiffnessMatrix=np.zeros((n, n)),
                dampingMatrix=np.zeros((n, n)),
                forceUserFunction=self.forces_uf,
            )
        )
        self.tyre_data = [
            (
                self.index[t["carrier"]],
                np.array(t["wheel_centre"]["position_body_m"]),
                np.array(t["load0"]),
                np.array(t["jacobian"]),
                t["spin_state"],
                np.array(t["wheel_centre"]["position_m"]),
                np.array(model["bodies"][self.index[t["carrier"]]]["rotation"]),
                t["surface"],
                np.array(t["rail_jacobian"]),
            )
            for t in tyres
        ]
        # Prescribed profiles per surface name (rail_response sets them).
        self.profiles = {}
        mbs.Assemble()

    # -- kinematics ---------------------------------------------------------------------------
    def body_state(self, q, q_t):
        """Per body: position, rotation matrix, velocity, angular velocity (ground axes), G."""
        states = []
        for k in range(self.n_bodies):
            c = self.reference[k] + q[6 * k : 6 * k + 6]
            angles = c[3:6]
            rot = rbu.RotXYZ2RotationMatrix(angles)
            g = rbu.RotXYZ2G(angles)
            v = np.array(q_t[6 * k : 6 * k + 3])
            w = g @ np.array(q_t[6 * k + 3 : 6 * k + 6])
            states.append((c[0:3], rot, v, w, g))
        return states

    def marker(self, states, m):
        """Position, rotation, velocity and angular velocity of an exported marker."""
        local = np.array(m["position_body_m"])
        local_rot = quat_to_matrix(m["orientation_wxyz"])
        if m["body"] == "ground":
            return local, local_rot, np.zeros(3), np.zeros(3), None
        k = self.index[m["body"]]
        p, rot, v, w, _ = states[k]
        arm = rot @ local
        return p + arm, rot @ local_rot, v + np.cross(w, arm), w, k

    # -- force laws (docs/validation.md; the exported `force_law` texts) -----------------------
    @staticmethod
    def bushing(law, mi, mj):
        pi, ri, vi, wi, _ = mi
        pj, rj, vj, wj, _ = mj
        d = ri.T @ (pj - pi)
        omega_i = ri.T @ wi
        d_dot = ri.T @ (vj - vi) - np.cross(omega_i, d)
        elastic = np.array([characteristic(law["stiffness_n_per_m"][a], d[a]) for a in range(3)])
        f = np.array(law["preload_force_n"]) - elastic - np.array(law["damping_n_s_per_m"]) * d_dot
        m = np.zeros(3)
        krot = law["rotational_stiffness_n_m_per_rad"]
        crot = np.array(law["rotational_damping_n_m_s_per_rad"])
        pre_m = np.array(law["preload_moment_n_m"])
        rotational = (
            any(("linear" not in c) or c["linear"] != 0.0 for c in krot)
            or np.any(crot != 0.0)
            or np.any(pre_m != 0.0)
        )
        if rotational:
            q = matrix_to_quat(ri.T @ rj)
            w, vec = q[0], q[1:4]
            theta = 2.0 * vec
            grad = np.array([characteristic(krot[a], theta[a]) for a in range(3)]) - pre_m
            m = -(w * grad + np.cross(vec, grad)) - crot * (ri.T @ (wj - wi))
        return ri @ f, ri @ m, pj

    @staticmethod
    def cartesian(law, mi, mj):
        """Translational law with CartesianSpringDamper's semantics: ground axes, the preload
        as a constant ground-axes force, the forces at the two marker positions."""
        pi, ri, vi, _, _ = mi
        pj, _, vj, _, _ = mj
        d = pj - pi
        elastic = np.array([characteristic(law["stiffness_n_per_m"][a], d[a]) for a in range(3)])
        f = np.array(law["preload_force_n"]) - elastic - np.array(law["damping_n_s_per_m"]) * (vj - vi)
        return f, pi, pj

    @staticmethod
    def point_to_point(law, mi, mj):
        pi, _, vi, _, _ = mi
        pj, _, vj, _, _ = mj
        delta = pj - pi
        length = np.linalg.norm(delta)
        n = delta / length if length > 0 else np.zeros(3)
        tension = (
            law["preload_n"]
            + characteristic(law["stiffness_n_per_m"], length - law["free_length_m"])
            + law["damping_n_s_per_m"] * n.dot(vj - vi)
        )
        return -tension * n, np.zeros(3), pj

    @staticmethod
    def bump_stop(law, mi, mj):
        pi, ri, vi, wi, _ = mi
        pj, _, vj, _, _ = mj
        a = ri @ np.array(law["axis"])
        delta = pj - pi
        s = a.dot(delta) - law["gap_m"]
        if s <= 0:
            return np.zeros(3), np.zeros(3), pj
        rate = a.dot(vj - vi - np.cross(wi, delta))
        push = max(0.0, characteristic(law["stiffness_n_per_m"], s) + law["damping_n_s_per_m"] * rate)
        return -push * a, np.zeros(3), pj

    def forces(self, q, q_t, t=0.0):
        """Generalised forces of all elements on the body and spin coordinates at time t."""
        q = np.asarray(q)
        q_t = np.asarray(q_t)
        states = self.body_state(q, q_t)
        out = np.zeros(6 * self.n_bodies + self.n_spins)

        def apply(k, force, moment, point):
            if k is None:
                return
            p, _, _, _, g = states[k]
            out[6 * k : 6 * k + 3] += force
            out[6 * k + 3 : 6 * k + 6] += g.T @ (moment + np.cross(point - p, force))

        for el in self.model["elements"]:
            law = el["parameters"]
            mi = self.marker(states, el["marker_i"])
            mj = self.marker(states, el["marker_j"])
            kind = law["law"]
            if kind == "bushing" and self.connector_semantics:
                f, m, p = self.bushing(law, mi, mj)
                f_ground, pi, pj = self.cartesian(law, mi, mj)
                apply(mj[4], f_ground, m, pj)
                apply(mi[4], -f_ground, -m, pi)
                continue
            if kind == "bushing":
                f, m, p = self.bushing(law, mi, mj)
            elif kind == "point_to_point":
                f, m, p = self.point_to_point(law, mi, mj)
            else:
                f, m, p = self.bump_stop(law, mi, mj)
            apply(mj[4], f, m, p)
            apply(mi[4], -f, -m, p)
        spins = q_t[6 * self.n_bodies :]
        speed = self.model["speed_m_per_s"]
        for k, (body, local, load0, jac, spin_state, c0, r_carrier0, surface, rail_jac) in enumerate(self.tyre_data):
            p, rot, v, w, _ = states[body]
            arm = rot @ local
            centre = p + arm
            r0 = r_carrier0 @ np.eye(3)
            theta = Rotation.from_matrix(rot @ r0.T).as_rotvec()
            u = np.concatenate(
                [centre - c0, theta, v + np.cross(w, arm), w, [spins[spin_state] - self.spin0[spin_state]]]
            )
            load = load0 + jac @ u
            profile = self.profiles.get(surface)
            if profile is not None:
                load = load + rail_jac @ np.array(profile_sample(profile, speed * t + c0[0]))
            apply(body, load[0:3], load[3:6], centre)
            out[6 * self.n_bodies + spin_state] += self.spin_inertia[spin_state] * load[6]
        return out

    def forces_uf(self, mbs, t, item, q, q_t):
        self.evaluations += 1
        return self.forces(q, q_t, t)


def profile_sample(p, x):
    """Value (m) and slope of an exported prescribed profile at track coordinate x (m)."""
    s = x - p["start_m"]
    if not 0.0 <= s <= p["length_m"]:
        return 0.0, 0.0
    if p["shape"] == "bump":
        a = 2.0 * math.pi * s / p["length_m"]
        return 0.5 * p["height_m"] * (1.0 - math.cos(a)), 0.5 * p["height_m"] * 2.0 * math.pi / p["length_m"] * math.sin(a)
    if p["shape"] == "swept_sine":
        k0, k1, length = p["start_wavenumber_per_m"], p["end_wavenumber_per_m"], p["length_m"]
        phase = 2.0 * math.pi * (k0 * s + (k1 - k0) * s * s / (2.0 * length))
        rate = 2.0 * math.pi * (k0 + (k1 - k0) * s / length)
        return p["amplitude_m"] * math.sin(phase), p["amplitude_m"] * math.cos(phase) * rate
    raise ValueError(f"model.json: rail_responses[].profile.shape {p['shape']!r} unknown")


def rail_response(model, case):
    """Exudyn's response to one exported rail profile from the equilibrium at rest, RK44 at the
    exported step; returns times and, per output, the recorded bodies' coordinates as exported."""
    vehicle = Vehicle(model)
    vehicle.profiles = {case["surface"]: case["profile"]}
    mbs = vehicle.mbs
    from exudyn.itemInterface import SensorNode

    sensors = [
        mbs.AddSensor(
            SensorNode(nodeNumber=vehicle.nodes[vehicle.index[name]], storeInternal=True, outputVariableType=exu.OutputVariableType.Coordinates)
        )
        for name in case["bodies"]
    ]
    mbs.Assemble()
    settings = exu.SimulationSettings()
    end = case["time_s"][-1]
    settings.timeIntegration.endTime = end
    settings.timeIntegration.numberOfSteps = int(round(end / case["step_s"]))
    settings.timeIntegration.verboseMode = 0
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = case["step_s"]
    mbs.SolveDynamic(settings, solverType=exu.DynamicSolverType.RK44)
    ours_t = np.array(case["time_s"])
    columns = []
    for name, sensor in zip(case["bodies"], sensors):
        data = np.array(mbs.GetSensorStoredData(sensor))
        ref = vehicle.reference[vehicle.index[name]]
        r0 = rbu.RotXYZ2RotationMatrix(ref[3:6])
        rows = []
        for row in data:
            c = ref + row[1:7]
            theta = Rotation.from_matrix(rbu.RotXYZ2RotationMatrix(c[3:6]) @ r0.T).as_rotvec()
            rows.append(list(row[1:4]) + list(theta))
        rows = np.array(rows)
        columns += [np.interp(ours_t, data[:, 0], rows[:, k]) for k in range(6)]
    return ours_t, np.array(columns).T


def classify(model, lam, vectors, n_bodies):
    """Oscillatory modes with mass-weighted body shares and car-body labels (as ours)."""
    weights = []
    for b in model["bodies"]:
        j = np.array(b["inertia_kg_m2"])
        weights += [b["mass_kg"]] * 3 + [j[0, 0], j[1, 1], j[2, 2]]
    weights = np.array(weights)
    car = [k for k, b in enumerate(model["bodies"]) if b["name"] == "car_body"][0]
    dofs = ["x", "y", "z", "rx", "ry", "rz"]
    modes = []
    for k in np.argsort(np.abs(lam)):
        value = lam[k]
        if not (abs(value.imag) > 1e-9 * abs(value) and value.imag > 0):
            continue
        shape = vectors[: 6 * n_bodies, k]
        energy = weights * np.abs(shape) ** 2
        total = energy.sum()
        if total <= 0:
            continue
        shares = energy / total
        body_share = shares.reshape(n_bodies, 6).sum(axis=1)
        best = int(np.argmax(shares))
        modes.append(
            {
                "natural_frequency_hz": abs(value) / (2 * math.pi),
                "damped_frequency_hz": abs(value.imag) / (2 * math.pi),
                "damping_ratio": -value.real / abs(value),
                "eigenvalue": [value.real, value.imag],
                "dominant": f"{model['bodies'][best // 6]['name']}.{dofs[best % 6]}",
                "car_body_share": float(body_share[car]),
                "car_body_dominant": bool(body_share[car] > np.delete(body_share, car).max()),
                "car_body_dof": dofs[int(np.argmax(shares[6 * car : 6 * car + 6]))],
            }
        )
    sway = surge = 0
    car_modes = []
    for m in modes:
        if not m["car_body_dominant"]:
            continue
        dof = m["car_body_dof"]
        if dof == "x":
            surge += 1
            label = "surge (traction control)" if surge == 1 else "longitudinal (suspension)"
        elif dof in ("y", "rx"):
            sway += 1
            label = "lower sway (pendulum)" if sway == 1 else "upper sway (roll)"
        else:
            label = {"z": "bounce", "ry": "pitch", "rz": "yaw"}[dof]
        car_modes.append(dict(m, label=label))
    return modes, car_modes


def free_response(model):
    """Exudyn's free response to the exported velocity kick of the car body, RK4 (RK44) at the
    exported step; returns times, car-body coordinates as exported, wall time (s)."""
    r = model["response"]
    vehicle = Vehicle(model, kick=("car_body", r["car_body_velocity_m_per_s"], r["car_body_angular_velocity_rad_per_s"]))
    car = vehicle.index["car_body"]
    mbs = vehicle.mbs
    from exudyn.itemInterface import SensorNode

    sensor = mbs.AddSensor(
        SensorNode(nodeNumber=vehicle.nodes[car], storeInternal=True, outputVariableType=exu.OutputVariableType.Coordinates)
    )
    mbs.Assemble()
    settings = exu.SimulationSettings()
    end = r["time_s"][-1]
    settings.timeIntegration.endTime = end
    settings.timeIntegration.numberOfSteps = int(round(end / r["step_s"]))
    settings.timeIntegration.verboseMode = 0
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = r["step_s"]
    start = time.perf_counter()
    mbs.SolveDynamic(settings, solverType=exu.DynamicSolverType.RK44)
    wall = time.perf_counter() - start
    data = np.array(mbs.GetSensorStoredData(sensor))
    ref = vehicle.reference[car]
    r0 = rbu.RotXYZ2RotationMatrix(ref[3:6])
    rows = []
    for row in data:
        c = ref + row[1:7]
        rot = rbu.RotXYZ2RotationMatrix(c[3:6])
        theta = Rotation.from_matrix(rot @ r0.T).as_rotvec()
        rows.append(list(row[1:4]) + list(theta))
    times = data[:, 0]
    ours_t = np.array(r["time_s"])
    resampled = np.array([np.interp(ours_t, times, np.array(rows)[:, k]) for k in range(6)]).T
    return ours_t, resampled, wall, vehicle.evaluations


def main():
    model_path, out_dir = sys.argv[1], sys.argv[2]
    with open(model_path) as f:
        model = json.load(f)
    vehicle = Vehicle(model)
    n_bodies = vehicle.n_bodies

    # The exported equilibrium in Exudyn: residual of forces + gravity on every body.
    q0 = np.zeros(6 * n_bodies + vehicle.n_spins)
    qt0 = np.concatenate([np.zeros(6 * n_bodies), vehicle.spin0])
    residual = vehicle.forces(q0, qt0)
    gravity = np.array(model["gravity_m_per_s2"])
    force_residual = 0.0
    moment_residual = 0.0
    for k, b in enumerate(model["bodies"]):
        f = residual[6 * k : 6 * k + 3] + b["mass_kg"] * gravity
        force_residual = max(force_residual, np.abs(f).max())
        moment_residual = max(moment_residual, np.abs(residual[6 * k + 3 : 6 * k + 6]).max())
    spin_residual = np.abs(residual[6 * n_bodies :] / vehicle.spin_inertia).max()

    start = time.perf_counter()
    eig = vehicle.mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)
    eig_seconds = time.perf_counter() - start
    lam_exudyn = np.array(eig[0])
    m, k, d = solver.ComputeLinearizedSystem(vehicle.mbs)
    n = m.shape[0]
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k, -minv @ d]])
    lam, vectors = np.linalg.eig(a)
    # The two eigenvalue sets (Exudyn's solver, numpy on Exudyn's matrices) agree.
    osc = lambda values: np.sort_complex(values[(values.imag > 1e-9 * np.abs(values))])
    le, ln = osc(lam_exudyn), osc(lam)
    solver_difference = float(np.max(np.abs(le - ln) / np.abs(ln))) if len(le) == len(ln) else float("nan")

    modes, car_modes = classify(model, lam, vectors, n_bodies)
    ours_fiala = {m["label"]: m for m in model["modes"]["fiala_car_body"]}
    ours_linear = {m["label"]: m for m in model["modes"]["linear_tyres_car_body"]}

    rows = []
    worst_f = worst_z = 0.0
    for m in car_modes:
        ref = ours_linear.get(m["label"])
        fia = ours_fiala.get(m["label"])
        if ref is None:
            rows.append((m, None, fia, float("nan"), float("nan")))
            continue
        df = (m["natural_frequency_hz"] - ref["natural_frequency_hz"]) / ref["natural_frequency_hz"]
        dz = (m["damping_ratio"] - ref["damping_ratio"]) / ref["damping_ratio"]
        worst_f, worst_z = max(worst_f, abs(df)), max(worst_z, abs(dz))
        rows.append((m, ref, fia, df, dz))
    missing = [l for l in ours_linear if l not in {m["label"] for m in car_modes}]

    # Every oscillatory mode, paired with ours by nearest eigenvalue.
    ours_all = model["modes"]["linear_tyres_all"]
    all_rows = []
    worst_all = 0.0
    for o in ours_all:
        lam_o = o["natural_frequency_hz"]
        best = min(modes, key=lambda m: abs(m["natural_frequency_hz"] - lam_o) / lam_o + abs(m["damping_ratio"] - o["damping_ratio"]))
        rel = (best["natural_frequency_hz"] - lam_o) / lam_o
        worst_all = max(worst_all, abs(rel))
        all_rows.append((o, best, rel))

    # Time domain: the same free response in both codes.
    t, theirs, wall, response_evaluations = free_response(model)
    ours = np.array(model["response"]["car_body"])
    names = ["x (m)", "y (m)", "z (m)", "roll (rad)", "pitch (rad)", "yaw (rad)"]
    response_rows = []
    worst_response = 0.0
    for k in range(6):
        peak = np.abs(ours[:, k]).max()
        diff = np.abs(theirs[:, k] - ours[:, k]).max()
        worst_response = max(worst_response, diff / peak)
        response_rows.append((names[k], peak, diff, diff / peak))

    # Time domain: the rail-excited responses (linear tyres in both codes; ours with Fiala too).
    coordinate_names = ["x", "y", "z", "roll", "pitch", "yaw"]
    rail_results = []
    rail_tables = []
    worst_rail = 0.0
    for case in model["rail_responses"]:
        _, rail_theirs = rail_response(model, case)
        ours_lin = np.array(case["linear_tyres"])
        ours_fiala = np.array(case["fiala"])
        table = []
        for b, body in enumerate(case["bodies"]):
            for k in range(6):
                col = 6 * b + k
                peak = np.abs(ours_lin[:, col]).max()
                diff = np.abs(rail_theirs[:, col] - ours_lin[:, col]).max()
                fiala = np.abs(ours_fiala[:, col] - ours_lin[:, col]).max()
                worst_rail = max(worst_rail, diff / peak)
                table.append((f"{body} {coordinate_names[k]}", peak, diff, diff / peak, fiala / peak))
        rail_tables.append((case, table))
        rail_results.append(
            {
                "name": case["name"],
                "bodies": case["bodies"],
                "time_s": [float(x) for x in case["time_s"]],
                "response": [[float(x) for x in row] for row in rail_theirs],
            }
        )

    result = {
        "source": "Exudyn " + exu.__version__ + " from cargo xtask export (" + model["schema"] + ")",
        "load_case": model["load_case"],
        "speed_m_per_s": model["speed_m_per_s"],
        "frequency_tolerance": FREQUENCY_TOLERANCE,
        "damping_tolerance": DAMPING_TOLERANCE,
        "equilibrium_force_residual_n": force_residual,
        "equilibrium_moment_residual_n_m": moment_residual,
        "equilibrium_spin_rate_residual_rad_per_s2": float(spin_residual),
        "solver_difference": solver_difference,
        "response_max_difference_over_peak": worst_response,
        "response_wall_time_per_simulated_s": wall / t[-1],
        "response": {"time_s": [float(x) for x in t], "car_body": [[float(x) for x in row] for row in theirs]},
        "rail_response_max_difference_over_peak": worst_rail,
        "rail_responses": rail_results,
        "car_body_modes": [
            {key: m[key] for key in ("label", "natural_frequency_hz", "damped_frequency_hz", "damping_ratio", "car_body_share", "dominant")}
            for m in car_modes
        ],
        "modes": [
            {key: m[key] for key in ("natural_frequency_hz", "damped_frequency_hz", "damping_ratio", "dominant", "car_body_share")}
            for m in modes
        ],
    }
    with open(f"{out_dir}/modes.json", "w") as f:
        json.dump(result, f, indent=2)
        f.write("\n")

    lines = [
        "# Exudyn cross-check of the vehicle's modes",
        "",
        f"Model: `{model['source']}`, load case {model['load_case']}, V = {model['speed_m_per_s']:.3f} m/s, "
        f"{n_bodies} bodies, {len(model['elements'])} elements, {vehicle.n_spins} linearised tyres. "
        f"Exudyn {exu.__version__}: {n} coordinates, eigenvalues in {eig_seconds:.1f} s "
        f"({vehicle.evaluations} force evaluations).",
        "",
        f"Our equilibrium in Exudyn: largest net force {force_residual:.2e} N, moment {moment_residual:.2e} N·m, "
        f"spin acceleration {spin_residual:.2e} rad/s² (weight {model['equilibrium']['weight_n']:.0f} N).",
        f"Exudyn's eigenvalue solver against numpy on Exudyn's linearised M, K, D: {solver_difference:.1e} relative.",
        "",
        "## Car-body modes",
        "",
        "| mode | ours, Fiala (Hz) | ours, linear tyres (Hz) | Exudyn (Hz) | Δf/f | ζ ours | ζ Exudyn | Δζ/ζ | within 0.5 % / 2 % |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for m, ref, fia, df, dz in rows:
        ok = ref is not None and abs(df) <= FREQUENCY_TOLERANCE and abs(dz) <= DAMPING_TOLERANCE
        lines.append(
            f"| {m['label']} | {fia['natural_frequency_hz']:.4f} | {ref['natural_frequency_hz']:.4f} | "
            f"{m['natural_frequency_hz']:.4f} | {df:+.1e} | {ref['damping_ratio']:.4f} | "
            f"{m['damping_ratio']:.4f} | {dz:+.1e} | {'yes' if ok else 'NO'} |"
            if ref is not None and fia is not None
            else f"| {m['label']} | – | – | {m['natural_frequency_hz']:.4f} | – | – | {m['damping_ratio']:.4f} | – | NO (not ours) |"
        )
    for label in missing:
        lines.append(f"| {label} | – | {ours_linear[label]['natural_frequency_hz']:.4f} | – | – | – | – | – | NO (not found in Exudyn) |")
    lines += [
        "",
        f"Largest car-body difference (relative): frequency {worst_f:.1e}, damping ratio {worst_z:.1e} "
        f"(targets {FREQUENCY_TOLERANCE}, {DAMPING_TOLERANCE}).",
        "",
        "## Every oscillatory mode (ours with linear tyres, nearest Exudyn mode)",
        "",
        "| ours (Hz) | ζ | dominant | Exudyn (Hz) | ζ | dominant | Δf/f |",
        "|---|---|---|---|---|---|---|",
    ]
    for o, e, rel in all_rows:
        lines.append(
            f"| {o['natural_frequency_hz']:.4f} | {o['damping_ratio']:.4f} | {o['dominant']} | "
            f"{e['natural_frequency_hz']:.4f} | {e['damping_ratio']:.4f} | {e['dominant']} | {rel:+.1e} |"
        )
    lines += ["", f"Largest relative frequency difference over all {len(all_rows)} modes: {worst_all:.1e}.", ""]
    # The size of the connector-semantics difference (not used for the comparison above).
    emulated = Vehicle(model, connector_semantics=True)
    eig_c = emulated.mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)
    mc, kc, dc = solver.ComputeLinearizedSystem(emulated.mbs)
    ac = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.inv(mc) @ kc, -np.linalg.inv(mc) @ dc]])
    lam_c, vec_c = np.linalg.eig(ac)
    _, car_c = classify(model, lam_c, vec_c, n_bodies)
    semantics = {m["label"]: m for m in car_c}
    lines += [
        "## Size of the connector-semantics difference",
        "",
        "The same model with the bushings' and air springs' translational law evaluated as Exudyn's "
        "CartesianSpringDamper does (deflection and preload in ground axes instead of the rotating "
        "marker-i axes, each body's force at its own marker instead of both at marker j):",
        "",
        "| mode | ours (Hz) | connector semantics (Hz) | Δf/f | ζ ours | ζ connector semantics |",
        "|---|---|---|---|---|---|",
    ]
    worst_semantics = 0.0
    for label, ref in ours_linear.items():
        m = semantics.get(label)
        if m is None:
            lines.append(f"| {label} | {ref['natural_frequency_hz']:.4f} | (no such mode) | – | {ref['damping_ratio']:.4f} | – |")
            continue
        rel = (m["natural_frequency_hz"] - ref["natural_frequency_hz"]) / ref["natural_frequency_hz"]
        worst_semantics = max(worst_semantics, abs(rel))
        lines.append(
            f"| {label} | {ref['natural_frequency_hz']:.4f} | {m['natural_frequency_hz']:.4f} | {100 * rel:+.2f} % | "
            f"{ref['damping_ratio']:.4f} | {m['damping_ratio']:.4f} |"
        )
    lines += ["", f"Largest car-body frequency change: {100 * worst_semantics:.2f} %.", ""]
    del eig_c
    r = model["response"]
    lines += [
        "## Free response (linear tyres in both codes)",
        "",
        f"From the equilibrium, the car body kicked to v = {r['car_body_velocity_m_per_s']} m/s and "
        f"ω = {r['car_body_angular_velocity_rad_per_s']} rad/s (ground axes); {t[-1]:.1f} s, RK4 at "
        f"{r['step_s']} s in both codes (ours on quaternions, Exudyn's RK44 on Tait-Bryan angles), "
        f"compared at every {t[1] - t[0]:.3f} s.",
        "",
        "| car-body coordinate | peak (ours) | largest difference | difference / peak |",
        "|---|---|---|---|",
    ]
    for name, peak, diff, rel in response_rows:
        lines.append(f"| {name} | {peak:.4e} | {diff:.2e} | {rel:.1e} |")
    lines += [
        "",
        f"Largest difference / peak: {worst_response:.1e} (target 1e-2).",
        "",
        f"Wall time per simulated second: ours {r['wall_time_s'] / t[-1]:.4f} s (Rust, RK4), Exudyn "
        f"{wall / t[-1]:.2f} s (RK44 with the force laws in a Python user function, "
        f"{response_evaluations} evaluations). Timings depend on the machine's load.",
        "",
    ]
    lines += ["## Rail-excited responses (linear tyres in both codes; ours with Fiala contacts)", ""]
    for case, table in rail_tables:
        p = case["profile"]
        shape = ", ".join(f"{key} = {value:.6g}" for key, value in p.items() if key != "shape")
        lines += [
            f"### {case['name']}",
            "",
            f"Surface `{case['surface']}`, profile {p['shape']} ({shape}); from the equilibrium at rest, "
            f"{case['time_s'][-1]:.1f} s, RK4 at {case['step_s']} s in both codes, compared at every "
            f"{case['time_s'][1] - case['time_s'][0]:.3f} s. Last column: our Fiala model against our linear tyres.",
            "",
            "| coordinate (m, rad) | peak (ours, linear) | largest difference Exudyn | / peak | Fiala − linear / peak |",
            "|---|---|---|---|---|",
        ]
        for name, peak, diff, rel, fiala in table:
            lines.append(f"| {name} | {peak:.4e} | {diff:.2e} | {rel:.1e} | {fiala:.1e} |")
        lines.append("")
    lines += [f"Largest rail-excited difference / peak (Exudyn against ours): {worst_rail:.1e} (target 1e-2).", ""]
    with open(f"{out_dir}/report.md", "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines[:20 + len(rows)]))
    ok = worst_f <= FREQUENCY_TOLERANCE and worst_z <= DAMPING_TOLERANCE and not missing and worst_response <= 0.01 and worst_rail <= 0.01
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
