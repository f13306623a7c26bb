"""Round trips of the message conversions, and their refusal of non-finite values."""
import math

import numpy as np
import pytest
from ramp_msgs_py import conversions as cv


def test_time_round_trip():
    for t in (0.0, 1e-9, 1.5, 12345.000000001):
        assert cv.from_time(cv.to_time(t)) == pytest.approx(t, abs=1e-9)
    with pytest.raises(cv.NonFiniteError):
        cv.to_time(math.nan)
    assert cv.from_time(cv.clock(2.25).clock) == 2.25


def test_joint_state_round_trip():
    msg = cv.joint_state(["a", "b"], [1.0, 2.0], [0.1, 0.2], [0.0, -1.0], 3.5)
    names, q, v, e, t = cv.joint_state_to_arrays(msg)
    assert names == ["a", "b"] and t == 3.5
    np.testing.assert_array_equal(q, [1, 2])
    np.testing.assert_array_equal(v, [0.1, 0.2])
    np.testing.assert_array_equal(e, [0, -1])
    with pytest.raises(cv.NonFiniteError, match="joint velocity"):
        cv.joint_state(["a"], [1.0], [math.nan], [0.0], 0.0)


def test_odometry_round_trip():
    msg = cv.odometry([1, 2, 3], [0, 0, 0.6, 0.8], [0.1, 0, 0], [0, 0, 0.2], 1.0)
    assert msg.header.frame_id == "world" and msg.child_frame_id == "base_link"
    p, o, lin, ang, t = cv.odometry_to_arrays(msg)
    np.testing.assert_array_equal(p, [1, 2, 3])
    np.testing.assert_array_equal(o, [0, 0, 0.6, 0.8])
    np.testing.assert_array_equal(lin, [0.1, 0, 0])
    np.testing.assert_array_equal(ang, [0, 0, 0.2])


def test_wrench_round_trip():
    f, m, t = cv.wrench_to_arrays(cv.wrench_stamped([1, -2, 3], [0, 0, 0.5], 0.25))
    np.testing.assert_array_equal(f, [1, -2, 3])
    np.testing.assert_array_equal(m, [0, 0, 0.5])
    assert t == 0.25
    with pytest.raises(cv.NonFiniteError):
        cv.wrench_stamped([math.inf, 0, 0], [0, 0, 0], 0.0)


def test_joint_trajectory_round_trip():
    msg = cv.joint_trajectory(["a", "b"], [0.5, 1.25], [[1, 2], [3, 4]], [[0.1, 0.2], [0, 0]],
                              start=7.0)
    names, times, pos, vel, start = cv.joint_trajectory_to_arrays(msg)
    assert names == ["a", "b"] and times == [0.5, 1.25] and start == 7.0
    assert pos == [[1, 2], [3, 4]] and vel == [[0.1, 0.2], [0, 0]]
    no_vel = cv.joint_trajectory(["a"], [1.0], [[1.0]])
    assert cv.joint_trajectory_to_arrays(no_vel)[3] is None


def test_event_round_trip():
    msg = cv.event(1.5, "detached", limb="lf", pull_N=0.95)
    assert cv.event_from_msg(msg) == {"t": 1.5, "kind": "detached", "limb": "lf", "pull_N": 0.95}
    with pytest.raises(ValueError):
        cv.event(0.0, "error", value=math.nan)


def test_base_trajectory_round_trip_and_refuses_nan():
    rng = np.random.default_rng(5)
    times = np.array([0.1, 0.2, 0.35])
    pos, lin, ang = rng.normal(size=(3, 3)), rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    quat = rng.normal(size=(3, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    msg = cv.base_trajectory(times, pos, quat, lin, ang)
    assert msg.joint_names == ["base_link"] and msg.header.frame_id == "world"
    back = cv.base_trajectory_to_arrays(msg)
    for a, b in zip(back, (times, pos, quat, lin, ang)):
        assert np.allclose(a, b, atol=1e-9)
    pos[1, 2] = np.nan
    with pytest.raises(cv.NonFiniteError, match="base position"):
        cv.base_trajectory(times, pos, quat, lin, ang)


def test_markers_carry_their_points():
    from visualization_msgs.msg import Marker
    path = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.04], [0.2, 0.0, 0.0]])
    line = cv.line_marker("swing_path", 2, path, (0.0, 0.0, 1.0, 1.0), 3.0)
    assert line.type == Marker.LINE_STRIP and line.id == 2 and line.ns == "swing_path"
    assert [(p.x, p.y, p.z) for p in line.points] == [tuple(p) for p in path]
    arrow = cv.arrow_marker("reaction", 0, [0.1, 0.1, 0.0], [0.0, 0.0, -0.05], (1, 0, 0, 1), 1.0)
    assert arrow.type == Marker.ARROW and arrow.points[1].z == pytest.approx(-0.05)
    with pytest.raises(cv.NonFiniteError):
        cv.points_marker("contacts", 0, [[0.0, np.inf, 0.0]], (0, 1, 0, 1), 0.0)


def test_diagnostics_round_trip():
    st = cv.diagnostic_status("planner: gripper lf", "warn", "tension 75% of the holding force",
                              {"tension_N": "0.675", "margin_N": "0.225"}, "hubrobo")
    msg = cv.diagnostic_array(2.5, [st])
    assert cv.from_time(msg.header.stamp) == 2.5
    assert cv.diagnostic_to_dict(msg.status[0]) == {
        "name": "planner: gripper lf", "level": "warn",
        "message": "tension 75% of the holding force",
        "values": {"tension_N": "0.675", "margin_N": "0.225"}}
    with pytest.raises(ValueError, match="diagnostic level"):
        cv.diagnostic_status("x", "panic", "", {})
