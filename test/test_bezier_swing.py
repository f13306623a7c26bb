"""Bezier basis and swing trajectories against independent identities (finite differences,
the binomial theorem, boundary conditions)."""
import numpy as np
import pytest

from ramp_planner import bezier, swing

RNG = np.random.default_rng(31)


def central_difference(f, t, h=1e-5):
    return (f(t + h) - f(t - h)) / (2 * h)


def test_bernstein_partition_of_unity_and_endpoints():
    s = np.linspace(0, 1, 41)
    for n in (1, 3, 7):
        b = bezier.bernstein(n, s)
        assert np.allclose(b.sum(axis=1), 1.0, atol=1e-14)
        assert np.all(b >= -1e-15)
        assert np.allclose(b[0], np.eye(n + 1)[0]) and np.allclose(b[-1], np.eye(n + 1)[-1])
        # Derivatives of a partition of unity sum to zero.
        for k in (1, 2, 3):
            assert np.allclose(bezier.bernstein(n, s, k).sum(axis=1), 0.0, atol=1e-9)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_bezier_derivatives_match_finite_differences(order):
    points = RNG.normal(size=(8, 3))
    s = np.linspace(0.05, 0.95, 17)
    f = lambda x: bezier.evaluate(points, x, order - 1)  # noqa: E731
    assert np.allclose(bezier.evaluate(points, s, order), central_difference(f, s),
                       rtol=1e-6, atol=1e-6 * 10 ** order)


def test_bezier_of_a_line_is_the_line():
    """Control points evenly spaced on a line reproduce x(s) = p0 + s (p1 - p0) (linear
    precision), so the first derivative is p1 - p0 and the second zero."""
    p0, p1 = RNG.normal(size=3), RNG.normal(size=3)
    points = np.array([p0 + i / 7 * (p1 - p0) for i in range(8)])
    s = np.linspace(0, 1, 11)
    assert np.allclose(bezier.evaluate(points, s), p0 + s[:, None] * (p1 - p0))
    assert np.allclose(bezier.evaluate(points, s, 1), p1 - p0)
    assert np.allclose(bezier.evaluate(points, s, 2), 0.0, atol=1e-10)


def test_lrst_boundary_conditions():
    start, goal = np.array([0.1, 0.2, 0.0]), np.array([0.18, 0.2, 0.0])
    a3, a4 = RNG.normal(size=3), RNG.normal(size=3)
    period = 1.5
    curve = swing.BezierSwing(bezier.lrst_control_points(start, goal, a3, a4), period)
    assert np.allclose(curve.sample([0.0])[0], start) and np.allclose(curve.sample([period])[0], goal)
    for order in (1, 2):
        assert np.allclose(curve.sample([0.0, period], order), 0.0, atol=1e-12)
    # The third derivative is where a3, a4 first act at the ends: nonzero in general.
    assert np.linalg.norm(curve.sample([0.0], 3)) > 1e-6
    # Time derivatives are s derivatives over T^k.
    t = np.linspace(0.1, 1.4, 9)
    f = lambda x: curve.sample(x, 1)  # noqa: E731
    assert np.allclose(curve.sample(t, 2), central_difference(f, t), atol=1e-6)


def test_lrst_control_points_build_casadi_expressions():
    import casadi as ca
    a3, a4 = ca.SX.sym("a3", 3), ca.SX.sym("a4", 3)
    pts = bezier.lrst_control_points(np.zeros(3), np.ones(3), a3, a4)
    f = ca.Function("f", [a3, a4], [pts])
    v3, v4 = RNG.normal(size=3), RNG.normal(size=3)
    assert np.allclose(np.array(f(v3, v4)), bezier.lrst_control_points(np.zeros(3), np.ones(3), v3, v4))


def test_baseline_via_point_spline():
    start, goal = np.array([0.14, 0.14, 0.01]), np.array([0.22, 0.14, 0.01])
    normal, height, period = np.array([0.0, 0.0, 1.0]), 0.04, 1.5
    bl = swing.baseline_swing(start, goal, height, period, normal)
    assert np.allclose(bl.sample([0.0])[0], start) and np.allclose(bl.sample([period])[0], goal)
    assert np.allclose(bl.sample([0.0, period], 1), 0.0, atol=1e-12)
    assert np.allclose(bl.sample([0.0, period], 2), 0.0, atol=1e-10)
    via = bl.sample([period / 2])[0]
    assert np.allclose(via, 0.5 * (start + goal) + height * normal)
    t = np.linspace(0, period, 1501)
    heights = (bl.sample(t) - start) @ normal
    assert abs(heights.max() - height) < 1e-9  # the apex is the via point
    # C2 across the via point and derivatives consistent with finite differences.
    eps = 1e-7
    for order in (0, 1, 2):
        a, b = bl.sample([period / 2 - eps], order)[0], bl.sample([period / 2 + eps], order)[0]
        assert np.allclose(a, b, atol=1e-5)
    tt = np.linspace(0.05, 1.45, 15)
    tt = tt[np.abs(tt - period / 2) > 1e-3]
    for order in (1, 2):
        f = lambda x, o=order: bl.sample(x, o - 1)  # noqa: E731
        assert np.allclose(bl.sample(tt, order), central_difference(f, tt), atol=1e-6)


@pytest.mark.parametrize("kwargs, match", [
    (dict(period=-1.0), "period"), (dict(period=0.0), "period"), (dict(period=np.nan), "period"),
    (dict(height=-0.01), "height"), (dict(normal=[0, 0, 2.0]), "unit"),
    (dict(goal=[0, np.nan, 0]), "goal"), (dict(goal=[0, 0]), "size"),
])
def test_baseline_bad_parameters(kwargs, match):
    args = dict(start=[0, 0, 0], goal=[0.1, 0, 0], height=0.04, period=1.5, normal=[0, 0, 1])
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        swing.baseline_swing(**args)
