"""Time laws along a polyline: exact limits, unchanged geometry, closed-form durations."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.trajectory.timing import (
    DEFAULT_ACCELERATION_LIMITS,
    TimingSettings,
    joint_limits,
    time_waypoints,
    trapezoid_duration,
)

#: Panda's URDF velocity limits and MoveIt's acceleration limits, for 7-joint test paths.
VEL = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
ACC = np.array(DEFAULT_ACCELERATION_LIMITS["panda"])
METHODS = ("toppra", "trapezoid")


def _distance_to_polyline(points: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Distance of each point to the polyline through the waypoints w, shape (m,)."""
    best = np.full(len(points), np.inf)
    for a, b in itertools.pairwise(w):
        d = b - a
        t = np.clip((points - a) @ d / max(float(d @ d), 1e-300), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + t[:, None] * d), axis=1))
    return best


def _random_path(seed: int, k: int = 8) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(scale=0.3, size=(k, 7)), axis=0)


def test_baseline_duration_is_the_closed_form_trapezoid_and_triangle():
    """The baseline is exact: L/V + V/A on a long segment, 2·sqrt(L/A) on a short one."""
    vel, acc = np.array([1.0, 2.0]), np.array([2.0, 1.0])
    # Along (1, 0): V = 1, A = 2; L = 3 >= V²/A = 0.5 -> 3/1 + 1/2.
    assert trapezoid_duration([[0, 0], [3, 0]], vel, acc) == pytest.approx(3.5, rel=1e-15)
    # Along (0, 1): V = 2, A = 1; L = 1 < V²/A = 4 -> triangle 2·sqrt(1/1).
    assert trapezoid_duration([[0, 0], [0, 1]], vel, acc) == pytest.approx(2.0, rel=1e-15)
    # Two segments stop at the waypoint between them: durations add.
    total = trapezoid_duration([[0, 0], [3, 0], [3, 1]], vel, acc)
    assert total == pytest.approx(5.5, rel=1e-15)


def test_toppra_on_a_straight_line_is_the_optimal_trapezoid_up_to_its_grid():
    """On a line the trapezoid is time-optimal: toppra may not beat it, and must come close.

    The line is cut into collinear pieces, which a law along the polyline passes at speed
    (the baseline stops at each, so it is slower)."""
    a, b = np.zeros(7), np.array([0.8, -0.5, 0.3, 0.9, -1.2, 0.4, 0.1])
    w = np.linspace(a, b, 6)
    d = (b - a) / np.linalg.norm(b - a)
    v_path, a_path = np.min(VEL / np.abs(d)), np.min(ACC / np.abs(d))
    length = float(np.linalg.norm(b - a))
    optimal = (
        length / v_path + v_path / a_path
        if length >= v_path**2 / a_path
        else 2 * np.sqrt(length / a_path)
    )
    traj = time_waypoints(w, VEL, ACC, settings=TimingSettings(method="toppra"))
    assert optimal * (1 - 1e-9) <= traj.duration <= optimal * 1.005
    assert traj.baseline_duration == pytest.approx(
        sum(trapezoid_duration(w[i : i + 2], VEL, ACC) for i in range(5)), rel=1e-12
    )
    assert traj.baseline_duration > traj.duration * 1.5  # five stops instead of none


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_sample_respects_the_limits_within_1e_6(method, seed):
    """The promise to a controller: no sample exceeds a velocity or acceleration limit."""
    traj = time_waypoints(_random_path(seed), VEL, ACC, settings=TimingSettings(method=method))
    dv, da = traj.limit_excess()
    assert dv <= 1e-6 and da <= 1e-6, (dv, da)
    _v_use, a_use = traj.limit_usage()
    assert a_use > 0.999  # time-optimal laws saturate an acceleration limit somewhere
    assert traj.info["time_scale"] < 1 + 1e-6


@pytest.mark.parametrize("method", METHODS)
def test_samples_stay_on_the_certified_polyline_and_hit_every_waypoint(method):
    """The certificate holds only if the geometry is unchanged."""
    w = _random_path(3)
    traj = time_waypoints(w, VEL, ACC, settings=TimingSettings(method=method, dt=0.003))
    assert np.max(_distance_to_polyline(traj.positions, w)) < 1e-12
    for k, t in enumerate(traj.waypoint_times):
        i = int(np.argmin(np.abs(traj.times - t)))
        assert traj.times[i] == pytest.approx(t, abs=1e-12)
        np.testing.assert_array_equal(traj.positions[i], w[k])
    np.testing.assert_array_equal(traj.positions[0], w[0])
    np.testing.assert_array_equal(traj.positions[-1], w[-1])
    np.testing.assert_array_equal(traj.velocities[[0, -1]], 0.0)
    assert np.all(np.diff(traj.waypoint_times) > 0)
    # The replay interpolates the samples: that stays on the polyline too.
    between = traj.at(np.linspace(0.0, traj.duration, 2001))
    assert np.max(_distance_to_polyline(between, w)) < 1e-12


@pytest.mark.parametrize("method", METHODS)
def test_velocities_and_accelerations_are_the_derivatives_of_the_positions(method):
    """Sampled values must belong to one motion: q(t+h) - q(t) = h·(v(t) + v(t+h))/2 exactly
    under constant acceleration, and within a_max·h² across a switch."""
    traj = time_waypoints(
        _random_path(4), VEL, ACC, settings=TimingSettings(method=method, dt=1e-3)
    )
    h = np.diff(traj.times)[:, None]
    dq = np.diff(traj.positions, axis=0)
    trapezoid = h * 0.5 * (traj.velocities[1:] + traj.velocities[:-1])
    assert np.all(np.abs(dq - trapezoid) <= ACC * h**2 + 1e-12)
    dv = np.diff(traj.velocities, axis=0)
    inside = np.all(traj.accelerations[1:] == traj.accelerations[:-1], axis=1)  # one piece
    np.testing.assert_allclose(dv[inside], (h * traj.accelerations[:-1])[inside], atol=1e-9)


def test_a_sharp_corner_is_a_stop_and_a_collinear_waypoint_is_not():
    """Following a polyline exactly with bounded acceleration means stopping where it turns."""
    w = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0]])
    traj = time_waypoints(w, [1.0, 1.0], [1.0, 1.0], settings=TimingSettings(dt=0.005))
    t_mid, t_corner = traj.waypoint_times[1], traj.waypoint_times[2]
    speed = np.linalg.norm(traj.velocities, axis=1)
    assert speed[np.argmin(np.abs(traj.times - t_corner))] <= 1e-6
    assert speed[np.argmin(np.abs(traj.times - t_mid))] > 0.9  # passed at (nearly) full speed
    assert traj.info["stops"] == 1
    assert traj.info["max_corner_jump"] <= 1e-6 * (1 + 1e-9)
    # Two rest-to-rest laws: 2 m along x (V = A = 1: 2/1 + 1/1 = 3 s) then 1 m along y (2 s).
    assert traj.duration == pytest.approx(5.0, rel=5e-3)


def test_a_path_that_does_not_move_takes_no_time():
    traj = time_waypoints([[0.1, 0.2], [0.1, 0.2]], [1.0, 1.0], [1.0, 1.0])
    assert traj.duration == 0.0 and traj.baseline_duration == 0.0
    np.testing.assert_array_equal(traj.positions, [[0.1, 0.2]])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"acceleration_limits": (-1.0,)}, "acceleration_limits[0] = -1 is not a valid limit"),
        ({"velocity_limits": (1.0, 0.0)}, "velocity_limits[1] = 0 is not a valid limit"),
        ({"acceleration_limits": (float("nan"),)}, "must be finite numbers > 0"),
        ({"velocity_scale": 1.5}, "velocity_scale must be in (0, 1]"),
        ({"acceleration_scale": 0.0}, "acceleration_scale must be a finite number > 0"),
        ({"method": "linear"}, "timing method must be one of ['toppra', 'trapezoid']"),
        ({"dt": -0.01}, "dt must be a finite number > 0"),
        ({"corner_tolerance": 0.0}, "corner_tolerance must be a finite number > 0"),
    ],
)
def test_bad_timing_settings_name_the_value(kwargs, message):
    with pytest.raises(InvalidInputError) as err:
        TimingSettings(**kwargs)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_joint_limits_come_from_the_urdf_and_the_robot_default():
    """Panda: the URDF's velocity limits and MoveIt's acceleration limits, then the scales."""
    from wosmanip.robot import load_robot

    panda = load_robot("panda")
    vel, acc, sources = joint_limits(panda, TimingSettings(acceleration_scale=0.5))
    np.testing.assert_allclose(vel, VEL)
    np.testing.assert_allclose(acc, 0.5 * ACC)
    assert sources["velocity_limits"] == "URDF" and sources["acceleration_limits"].startswith(
        "default"
    )
    with pytest.raises(InvalidInputError, match="has 3 values; robot 'panda' has 7"):
        joint_limits(panda, TimingSettings(acceleration_limits=(1.0, 2.0, 3.0)))


def test_a_robot_without_default_acceleration_limits_asks_for_them():
    from wosmanip.robot import load_robot

    with pytest.raises(InvalidInputError, match="'xarm7' has no default acceleration limits"):
        joint_limits(load_robot("xarm7"))
    _, acc, _ = joint_limits(load_robot("xarm7"), TimingSettings(acceleration_limits=(3.0,)))
    np.testing.assert_array_equal(acc, np.full(7, 3.0))


def test_a_grid_toppra_fails_on_is_retried_finer_then_reported(monkeypatch):
    """toppra's reachability passes can fail numerically on a path with many stops."""
    from wosmanip.errors import WosmanipError
    from wosmanip.trajectory import timing

    real = timing._toppra_on_grid
    sizes = []

    def flaky(line, acc, settings, size):
        sizes.append(size)
        return None if len(sizes) == 1 else real(line, acc, settings, size)

    monkeypatch.setattr(timing, "_toppra_on_grid", flaky)
    w = _random_path(5, k=3)
    traj = time_waypoints(w, VEL, ACC, settings=TimingSettings(grid=100))
    assert sizes == [100, 201] and traj.info["grid"] == 201
    assert max(traj.limit_excess()) <= 1e-6

    monkeypatch.setattr(timing, "_toppra_on_grid", lambda *args: None)
    with pytest.raises(WosmanipError, match=r"toppra found no time law .* method 'trapezoid'"):
        time_waypoints(w, VEL, ACC)
