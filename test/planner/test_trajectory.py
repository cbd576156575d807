"""uvms_planner/trajectory.py: the scenario EE trajectories (MATH.md 7.1) in NED."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from uvms_model.frames import rotation_from_rpy
from uvms_planner.trajectory import (
    AnchoredTrajectory,
    ArcTrajectory,
    HelixTrajectory,
    LineTrajectory,
    ScenarioError,
    WaypointTrajectory,
    heading,
    time_law,
    trajectory_from_config,
    yaw_rotation,
)

SCENARIOS = Path(__file__).resolve().parents[2] / "config" / "scenarios"
SCENARIO_FILES = ["paper_arc.yaml", "straight_line.yaml", "waypoints_demo.yaml"]
R0 = rotation_from_rpy(np.deg2rad([139.0, 0.0, 90.0]))
A = np.array([-0.90, 0.70, 0.0])
B = np.array([-2.11, 1.10, 1.35])
ARC = {
    "type": "arc",
    "start_m": A.tolist(),
    "end_m": B.tolist(),
    "centre_m": [-2.60, 1.20, -0.36],
    "duration_s": 30.0,
    "time_law": "cubic",
}


HELIX = {
    "type": "helix",
    "start_m": A.tolist(),
    "centre_m": [-1.40, 0.70, 0.20],
    "axis": [0.0, 0.0, 2.0],  # normalised: down (NED)
    "angle_deg": 540.0,
    "rise_m": 0.3,
    "duration_s": 30.0,
}
HELIX_END = [-1.90, 0.70, 0.30]  # 1.5 turns: opposite A across the axis, 0.3 m deeper
CIRCLE = {k: v for k, v in HELIX.items() if k != "rise_m"} | {"type": "circle", "angle_deg": -360}
END_RPY = [120.0, 15.0, 100.0]
TURNING_LINE = {"type": "line", "start_m": A.tolist(), "end_m": B.tolist(), "duration_s": 20.0}
TURNING_LINE["end_rpy_deg"] = END_RPY
NEW_KINDS = {"helix": HELIX, "circle": CIRCLE, "turning_line": TURNING_LINE}


def _scenario(name):
    path = SCENARIOS / name
    section = yaml.safe_load(path.read_text())["trajectory"]
    return trajectory_from_config(section, R0, source=str(path))


@pytest.fixture(params=SCENARIO_FILES)
def trajectory(request):
    return _scenario(request.param)


# An EE somewhere else (3 m north-east, 1 m deeper, another attitude) and a vehicle turned by 60°.
ANCHOR_P = np.array([2.0, -3.0, 1.0])
ANCHOR_R = rotation_from_rpy(np.deg2rad([100.0, 20.0, -30.0]))
ANCHOR_YAW = np.deg2rad(60.0)
ANCHORED = ("anchored_arc", "anchored_turning_line")


def _anchored(name):
    base = _scenario("paper_arc.yaml") if name == "anchored_arc" else _new("turning_line")
    return AnchoredTrajectory(base, ANCHOR_P, ANCHOR_R, ANCHOR_YAW)


def _new(kind):
    return trajectory_from_config(NEW_KINDS[kind], R0)


@pytest.fixture(params=SCENARIO_FILES + list(NEW_KINDS) + list(ANCHORED))
def any_trajectory(request):
    """Every kind: the scenario files', the helix, circle and turning line, two anchored."""
    if request.param in NEW_KINDS:
        return _new(request.param)
    if request.param in ANCHORED:
        return _anchored(request.param)
    return _scenario(request.param)


def _interior_times(trajectory, seed, n=40, h=1e-3):
    """Random times away from the ends and from waypoint times (where ω̇ jumps)."""
    rng = np.random.default_rng(seed)
    ts = rng.uniform(0.01, trajectory.duration - 0.01, 4 * n)
    if isinstance(trajectory, WaypointTrajectory):
        gap = np.min(np.abs(ts[:, None] - trajectory.times[None, :]), axis=1)
        ts = ts[gap > 10 * h]
    return ts[:n]


def _vee(S):
    return np.stack([S[..., 2, 1], S[..., 0, 2], S[..., 1, 0]], axis=-1)


def test_arc_starts_at_A_and_ends_at_B_exactly():
    arc = _scenario("paper_arc.yaml")
    assert isinstance(arc, ArcTrajectory)
    np.testing.assert_allclose(arc.sample(0.0).p, A, rtol=0, atol=1e-12)
    np.testing.assert_allclose(arc.sample(30.0).p, B, rtol=0, atol=1e-12)


def test_arc_mid_point_matches_math_md():
    np.testing.assert_allclose(
        _scenario("paper_arc.yaml").sample(15.0).p, [-1.3258, 0.8512, 0.8551], atol=1e-3
    )


def test_arc_geometry_matches_math_md():
    arc = _scenario("paper_arc.yaml")
    assert arc.angle == pytest.approx(1.08696, abs=1e-5)
    ts = np.linspace(0.0, 30.0, 3001)
    speed = np.linalg.norm(arc.sample_many(ts).v, axis=1)
    assert speed.max() == pytest.approx(0.098, abs=1e-3)
    assert ts[np.argmax(speed)] == pytest.approx(15.0, abs=0.2)  # radius blend: not exactly 15


def test_every_kind_starts_and_ends_at_its_endpoints_at_rest(trajectory):
    for t in (0.0, trajectory.duration):
        sample = trajectory.sample(t)
        np.testing.assert_allclose(sample.v, 0.0, atol=1e-12)
        np.testing.assert_allclose(sample.omega, 0.0, atol=1e-12)
    np.testing.assert_allclose(trajectory.sample(0.0).p, A, atol=1e-12)
    np.testing.assert_allclose(trajectory.sample(trajectory.duration).p, B, atol=1e-12)


def test_start_is_held_before_zero_and_end_after_the_duration(any_trajectory):
    for t, t_edge in ((-5.0, 0.0), (any_trajectory.duration + 5.0, any_trajectory.duration)):
        held, edge = any_trajectory.sample(t), any_trajectory.sample(t_edge)
        np.testing.assert_allclose(held.p, edge.p, atol=1e-15)
        np.testing.assert_allclose(held.R, edge.R, atol=1e-15)
        for zero in (held.v, held.a, held.omega, held.omega_dot):
            np.testing.assert_array_equal(zero, 0.0)


@pytest.mark.parametrize("seed", range(3))
def test_velocity_and_acceleration_match_central_finite_differences(any_trajectory, seed):
    h = 1e-3
    ts = _interior_times(any_trajectory, seed, h=h)
    now, plus, minus = (any_trajectory.sample_many(ts + d) for d in (0.0, h, -h))
    np.testing.assert_allclose(now.v, (plus.p - minus.p) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(now.a, (plus.v - minus.v) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(now.a, (plus.p - 2 * now.p + minus.p) / h**2, atol=1e-6)


@pytest.mark.parametrize("seed", range(3))
def test_angular_velocity_matches_finite_differences_of_R(any_trajectory, seed):
    h = 1e-4
    ts = _interior_times(any_trajectory, seed, h=h)
    now, plus, minus = (any_trajectory.sample_many(ts + d) for d in (0.0, h, -h))
    # world-frame ω: the rotation vector of R(t+h) R(t-h)ᵀ over 2h
    relative = np.einsum("nij,nkj->nik", plus.R, minus.R)
    omega = Rotation.from_matrix(relative).as_rotvec() / (2 * h)
    np.testing.assert_allclose(now.omega, omega, atol=1e-8)
    np.testing.assert_allclose(now.omega_dot, (plus.omega - minus.omega) / (2 * h), atol=1e-8)
    # and Ṙ Rᵀ = S(ω)
    R_dot = (plus.R - minus.R) / (2 * h)
    np.testing.assert_allclose(_vee(R_dot @ np.swapaxes(now.R, 1, 2)), now.omega, atol=1e-8)


def test_waypoints_pass_through_their_positions_and_attitudes():
    section = yaml.safe_load((SCENARIOS / "waypoints_demo.yaml").read_text())["trajectory"]
    trajectory = trajectory_from_config(section, R0)
    for waypoint in section["waypoints"]:
        sample = trajectory.sample(waypoint["time_s"])
        np.testing.assert_allclose(sample.p, waypoint["position_m"], atol=1e-12)
        R = rotation_from_rpy(np.deg2rad(waypoint["rpy_deg"]))
        np.testing.assert_allclose(sample.R, R, atol=1e-12)
        np.testing.assert_allclose(sample.omega, 0.0, atol=1e-12)
    turns = [
        np.degrees(np.linalg.norm(Rotation.from_matrix(a.T @ b).as_rotvec()))
        for a, b in zip(trajectory.rotations[:-1], trajectory.rotations[1:], strict=True)
    ]
    assert all(10.0 < turn < 30.0 for turn in turns)


def test_waypoints_without_times_are_spread_over_the_duration():
    trajectory = trajectory_from_config(
        {
            "type": "waypoints",
            "duration_s": 12.0,
            "waypoints": [
                {"position_m": [0, 0, 0]},
                {"position_m": [1, 0, 0]},
                {"position_m": [1, 1, 0]},
            ],
        },
        R0,
    )
    np.testing.assert_allclose(trajectory.times, [0.0, 6.0, 12.0])
    np.testing.assert_allclose(trajectory.sample(6.0).p, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(trajectory.sample(3.0).R, R0, atol=1e-12)


@pytest.mark.parametrize("kind", ["paper_arc.yaml", "straight_line.yaml"])
def test_arc_and_line_hold_the_initial_orientation(kind):
    samples = _scenario(kind).sample_many(np.linspace(-1.0, 31.0, 50))
    np.testing.assert_array_equal(samples.R, np.broadcast_to(R0, (50, 3, 3)))
    np.testing.assert_array_equal(samples.omega, 0.0)


def test_quintic_time_law_also_starts_and_ends_with_zero_acceleration():
    arc = trajectory_from_config({**ARC, "time_law": "quintic"}, R0)
    for t in (0.0, 30.0):
        np.testing.assert_allclose(arc.sample(t).a, 0.0, atol=1e-12)
    np.testing.assert_allclose(arc.sample(30.0).p, B, atol=1e-12)


def test_sample_matches_sample_many(any_trajectory):
    ts = np.linspace(-1.0, any_trajectory.duration + 1.0, 7)
    many = any_trajectory.sample_many(ts)
    for i, t in enumerate(ts):
        one = any_trajectory.sample(t)
        for name in ("p", "v", "a", "R", "omega", "omega_dot"):
            np.testing.assert_allclose(getattr(one, name), getattr(many, name)[i], atol=1e-15)


def _waypoints(*times):
    return {
        "type": "waypoints",
        "waypoints": [
            {"position_m": [float(k), 0.0, 0.0], "time_s": t} for k, t in enumerate(times)
        ],
    }


@pytest.mark.parametrize(
    ("cfg", "named"),
    [
        ({**ARC, "speed": 1.0}, r"trajectory: unknown key\(s\) \['speed'\]"),
        ({k: v for k, v in ARC.items() if k != "duration_s"}, "trajectory.duration_s"),
        ({**ARC, "duration_s": -3.0}, "trajectory.duration_s"),
        ({**ARC, "duration_s": "long"}, "trajectory.duration_s"),
        ({**ARC, "start_m": [0.0, 1.0]}, "trajectory.start_m"),
        ({**ARC, "end_m": [0.0, 1.0, float("nan")]}, "trajectory.end_m"),
        ({**ARC, "time_law": "linear"}, "trajectory.time_law"),
        ({**ARC, "type": "spiral"}, "trajectory.type"),
        ({**ARC, "centre_m": A.tolist()}, "trajectory.centre_m"),
        ({**ARC, "centre_m": (2 * A - B).tolist()}, "trajectory.centre_m"),
        ({**ARC, "type": "line"}, r"trajectory: unknown key\(s\) \['centre_m'\]"),
        (_waypoints(0.0), "trajectory.waypoints"),
        (_waypoints(0.0, 5.0, 5.0), r"trajectory.waypoints\[2\].time_s"),
        (_waypoints(1.0, 5.0), r"trajectory.waypoints\[0\].time_s"),
        ({**_waypoints(0.0, 5.0), "duration_s": 6.0}, "trajectory.duration_s"),
        ({"type": "waypoints", "waypoints": [{"position_m": [0, 0, 0]}] * 2}, "duration_s"),
        (
            {"type": "waypoints", "waypoints": [{"position_m": [0, 0, 0], "yaw": 1}] * 2},
            r"trajectory\.waypoints\[0\]: unknown key\(s\) \['yaw'\]",
        ),
        ({**_waypoints(0.0, 5.0), "start_m": [0, 0, 0]}, r"trajectory: .*\['start_m'\]"),
        ({**HELIX, "axis": [0.0, 0.0, 0.0]}, r"trajectory\.axis: expected a non-zero direction"),
        (
            {**HELIX, "centre_m": [-0.9, 0.7, 3.0]},
            r"trajectory\.centre_m: start_m lies on the axis",
        ),
        ({**HELIX, "angle_deg": 0}, r"trajectory\.angle_deg: expected a non-zero sweep, got 0"),
        ({**HELIX, "rise_m": "deep"}, r"trajectory\.rise_m: expected a number, got 'deep'"),
        ({**HELIX, "end_m": B.tolist()}, r"trajectory: unknown key\(s\) \['end_m'\]"),
        (CIRCLE | {"rise_m": 0.3}, r"trajectory: unknown key\(s\) \['rise_m'\]"),
        ({**TURNING_LINE, "end_rpy_deg": [1.0, 2.0]}, r"trajectory\.end_rpy_deg: expected 3"),
        (
            {**TURNING_LINE, "end_rpy_deg": [-41.0, 0.0, 90.0]},
            r"trajectory\.end_rpy_deg: must turn the EE by at most 179 deg"
            r" .*got \[-41.0, 0.0, 90.0\] \(180.0 deg\)",
        ),
        ("arc", "trajectory"),
    ],
)
def test_bad_config_is_refused_naming_the_key(cfg, named):
    with pytest.raises(ScenarioError, match=named) as caught:
        trajectory_from_config(cfg, R0, source="bad.yaml")
    assert str(caught.value).startswith("bad.yaml: ")


def test_initial_rotation_must_be_a_rotation():
    with pytest.raises(ScenarioError, match="R0"):
        trajectory_from_config(ARC, np.diag([1.0, 1.0, -1.0]))


@pytest.mark.parametrize(
    ("kind", "end", "R_end"),
    [
        ("helix", HELIX_END, R0),
        ("circle", A, R0),
        ("turning_line", B, rotation_from_rpy(np.deg2rad(END_RPY))),
    ],
)
def test_new_kinds_start_at_A_and_end_at_rest_at_their_end(kind, end, R_end):
    trajectory = trajectory_from_config(NEW_KINDS[kind], R0)
    first, last = trajectory.sample(0.0), trajectory.sample(trajectory.duration)
    np.testing.assert_allclose(first.p, A, atol=1e-12)
    np.testing.assert_allclose(first.R, R0, atol=1e-12)
    np.testing.assert_allclose(last.p, end, atol=1e-12)
    np.testing.assert_allclose(last.R, R_end, atol=1e-12)
    for sample in (first, last):
        for zero in (sample.v, sample.omega):  # at rest (the cubic law's s̈ is not 0 there)
            np.testing.assert_allclose(zero, 0.0, atol=1e-12)


def test_helix_keeps_its_radius_and_rises_with_the_time_law():
    helix = trajectory_from_config(HELIX, R0)
    assert isinstance(helix, HelixTrajectory)
    ts = np.linspace(0.0, 30.0, 301)
    p = helix.sample_many(ts).p
    foot = np.array([-1.40, 0.70, 0.0])  # A's foot on the axis: the centre moved along it
    np.testing.assert_allclose(np.linalg.norm((p - foot)[:, :2], axis=1), 0.5, atol=1e-12)
    s = time_law("cubic", ts, 30.0)[0]
    np.testing.assert_allclose(p[:, 2], 0.3 * s, atol=1e-12)
    # 1.5 turns, right-handed about +z (down): from A (+x of the foot) towards +y first
    assert p[10, 1] > 0.70
    np.testing.assert_array_equal(helix.sample_many(ts).R, np.broadcast_to(R0, (301, 3, 3)))


def test_circle_runs_the_other_way_for_a_negative_angle():
    circle = trajectory_from_config(CIRCLE, R0)
    assert circle.sample(1.0).p[1] < 0.70
    assert np.linalg.norm(circle.sample(15.0).p - [-1.90, 0.70, 0.0]) < 1e-12  # half way round


def test_turning_line_turns_about_one_fixed_axis_by_the_slerp_angle():
    line = trajectory_from_config(TURNING_LINE, R0)
    assert isinstance(line, LineTrajectory)
    R1 = rotation_from_rpy(np.deg2rad(END_RPY))
    total = Rotation.from_matrix(R0.T @ R1).as_rotvec()
    ts = np.linspace(0.0, 20.0, 41)
    samples = line.sample_many(ts)
    s = time_law("cubic", ts, 20.0)[0]
    turned = Rotation.from_matrix(np.einsum("ji,njk->nik", R0, samples.R)).as_rotvec()
    np.testing.assert_allclose(turned, s[:, None] * total, atol=1e-12)
    axes = samples.omega[1:-1] / np.linalg.norm(samples.omega[1:-1], axis=1, keepdims=True)
    np.testing.assert_allclose(
        axes, np.broadcast_to(R0 @ total / np.linalg.norm(total), axes.shape)
    )


# --- anchored at the EE (the planner's trajectory_anchor: ee_at_arming) ------------------------


@pytest.mark.parametrize("name", ANCHORED)
def test_an_anchored_path_starts_at_the_given_ee_pose(name):
    start = _anchored(name).sample(0.0)
    np.testing.assert_allclose(start.p, ANCHOR_P, atol=1e-12)
    np.testing.assert_allclose(start.R, ANCHOR_R, atol=1e-12)


def test_an_anchored_path_is_the_base_turned_about_the_vertical():
    """The arc's chord A -> B, turned by +60° about NED z (north towards east), from the EE;
    its depth change kept (gravity direction), its length and timing kept."""
    arc, anchored = _scenario("paper_arc.yaml"), _anchored("anchored_arc")
    chord = anchored.sample(30.0).p - ANCHOR_P
    c, s = np.cos(ANCHOR_YAW), np.sin(ANCHOR_YAW)
    d = B - A
    np.testing.assert_allclose(chord, [c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]], atol=1e-12)
    ts = np.linspace(0.0, 30.0, 61)
    base, moved = arc.sample_many(ts), anchored.sample_many(ts)
    np.testing.assert_allclose(
        np.linalg.norm(moved.v, axis=1), np.linalg.norm(base.v, axis=1), atol=1e-12
    )
    np.testing.assert_allclose(moved.p[:, 2] - ANCHOR_P[2], base.p[:, 2] - A[2], atol=1e-12)
    assert anchored.duration == arc.duration
    # a path drawn "north" for a vehicle heading north goes east for one heading east
    north = LineTrajectory(np.zeros(3), np.array([1.0, 0, 0]), 1.0, np.eye(3))
    east = AnchoredTrajectory(north, np.zeros(3), np.eye(3), np.pi / 2).sample(1.0).p
    np.testing.assert_allclose(east, [0.0, 1.0, 0.0], atol=1e-12)


def test_an_anchored_path_turns_the_attitude_as_the_base_does():
    """R(t) R(0)ᵀ is the base's relative turn, turned by the yaw: its angle is the base's."""
    line, anchored = _new("turning_line"), _anchored("anchored_turning_line")
    ts = np.linspace(0.0, 20.0, 21)
    base, moved = line.sample_many(ts), anchored.sample_many(ts)
    turn = yaw_rotation(ANCHOR_YAW)
    for k in range(len(ts)):
        relative_base = base.R[k] @ base.R[0].T
        relative_moved = moved.R[k] @ moved.R[0].T
        np.testing.assert_allclose(relative_moved, turn @ relative_base @ turn.T, atol=1e-12)
    np.testing.assert_allclose(moved.omega, base.omega @ turn.T, atol=1e-12)


def test_anchoring_a_path_at_its_own_start_changes_nothing():
    arc = _scenario("paper_arc.yaml")
    same = AnchoredTrajectory(arc, A, R0, 0.0)
    ts = np.linspace(-1.0, 31.0, 97)
    base, moved = arc.sample_many(ts), same.sample_many(ts)
    for field in ("p", "v", "a", "R", "omega", "omega_dot"):
        np.testing.assert_allclose(getattr(moved, field), getattr(base, field), atol=1e-12)


def test_heading_is_the_yaw_of_the_body_x_axis():
    for psi in (0.0, 0.5, -2.0, 3.0):
        R = rotation_from_rpy([0.3, -0.4, psi])
        assert heading(R) == pytest.approx(psi, abs=1e-12)


@pytest.mark.parametrize("law", ["cubic", "quintic"])
def test_one_sample_of_an_arc_or_a_helix_is_the_batch_s_sample(law):
    """sample(t) runs the path formula on floats, sample_many on arrays: the same numbers (bit
    for bit with the cubic law; the quintic τ³ may round otherwise by an ulp)."""
    R0 = rotation_from_rpy(np.array([0.1, -0.2, 0.3]))
    paths = (
        ArcTrajectory(np.r_[1.0, 0.0, 0.0], np.r_[0.0, 1.0, 0.2], np.zeros(3), 10.0, R0, law),
        HelixTrajectory(
            np.r_[1.0, 0.0, 0.0], np.zeros(3), np.r_[0.0, 0.0, 1.0], 7.0, 0.5, 10.0, R0, law
        ),
    )
    ts = np.linspace(-1.0, 11.0, 97)
    for path in paths:
        many = path.sample_many(ts)
        for i, t in enumerate(ts):
            one = path.sample(float(t))
            for name in ("p", "v", "a", "R", "omega", "omega_dot"):
                got, want = getattr(one, name), getattr(many, name)[i]
                assert got.shape == want.shape
                if law == "cubic":
                    np.testing.assert_array_equal(got, want, err_msg=name)
                else:
                    np.testing.assert_allclose(got, want, rtol=0, atol=1e-15, err_msg=name)
