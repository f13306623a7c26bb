"""Swing trajectories of a gripper in task coordinates, and the paper's baseline swing.

Task coordinates are those of kinematics.py: (x, y, z) for HubRobo, (x, y, phi) for the planar
limb. The step height is measured along the robot's surface normal from the swing's START
point (the gait adds the release lift below it).

The baseline (the paper's "BL": from the current to the next grasping position through a via
point at the step height) is our choice of spline: two quintic segments, start -> via -> goal,
each half the period. The via point is the midpoint of start and goal raised by the step
height; at it the velocity is the mean velocity (goal - start) / T with no normal component
(the apex) and the acceleration is zero; velocity and acceleration are zero at both ends. So
the path is C2 and reaches exactly the step height, as a minimum-jerk via-point spline would.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import bezier


def _times(t) -> np.ndarray:
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if np.any(~np.isfinite(t)):
        raise ValueError("swing sample times must be finite")
    return t


@dataclass(frozen=True)
class BezierSwing:
    """A swing along a Bezier curve with control points ``points`` ((n+1) x d) over [0, T]."""

    points: np.ndarray
    period: float

    def sample(self, t, order: int = 0) -> np.ndarray:
        """The order-th time derivative at times t (clamped to [0, T]): (len(t) x d)."""
        t = np.clip(_times(t), 0.0, self.period)
        return bezier.time_basis(self.points.shape[0] - 1, t, self.period, order) @ self.points


def _quintic(p0, v0, a0, p1, v1, a1, tau: float) -> np.ndarray:
    """Coefficients (6 x d), lowest order first, of the quintic with these end states."""
    c = np.zeros((6, p0.size))
    c[0], c[1], c[2] = p0, v0, 0.5 * a0
    # The remaining three solve the end conditions at tau.
    m = np.array([[tau ** 3, tau ** 4, tau ** 5],
                  [3 * tau ** 2, 4 * tau ** 3, 5 * tau ** 4],
                  [6 * tau, 12 * tau ** 2, 20 * tau ** 3]])
    rhs = np.array([p1 - (p0 + v0 * tau + 0.5 * a0 * tau ** 2),
                    v1 - (v0 + a0 * tau),
                    a1 - a0])
    c[3:] = np.linalg.solve(m, rhs)
    return c


@dataclass(frozen=True)
class ViaPointSwing:
    """The baseline: start -> via point at the step height -> goal, two quintics (see above)."""

    start: np.ndarray
    via: np.ndarray
    goal: np.ndarray
    period: float
    coeffs: tuple[np.ndarray, np.ndarray]

    def sample(self, t, order: int = 0) -> np.ndarray:
        """The order-th time derivative at times t (clamped to [0, T]): (len(t) x d)."""
        if order < 0:
            raise ValueError(f"derivative order must be >= 0, got {order}")
        t = np.clip(_times(t), 0.0, self.period)
        half = 0.5 * self.period
        out = np.empty((t.size, self.start.size))
        for seg, mask, t0 in ((0, t < half, 0.0), (1, t >= half, half)):
            tau = t[mask] - t0
            c = self.coeffs[seg]
            powers = np.zeros((tau.size, 6))
            for k in range(order, 6):
                powers[:, k] = np.prod(np.arange(k - order + 1, k + 1)) * tau ** (k - order)
            out[mask] = powers @ c
        return out


def check_swing_inputs(start, goal, height, period, normal):
    """Validated (start, goal, height, period, normal) or a ValueError naming the bad one."""
    start = np.asarray(start, dtype=float).reshape(-1)
    goal = np.asarray(goal, dtype=float).reshape(-1)
    normal = np.asarray(normal, dtype=float).reshape(-1)
    if start.shape != goal.shape or start.shape != normal.shape:
        raise ValueError(f"start, goal and normal must have one size, got {start.size}, "
                         f"{goal.size}, {normal.size}")
    for name, v in (("start", start), ("goal", goal), ("normal", normal)):
        if np.any(~np.isfinite(v)):
            raise ValueError(f"swing {name} is not finite: {v.tolist()}")
    if abs(np.linalg.norm(normal) - 1.0) > 1e-9:
        raise ValueError(f"surface normal must be a unit vector, got {normal.tolist()}")
    height = float(height)
    if not np.isfinite(height) or height < 0.0:
        raise ValueError(f"step height must be >= 0 and finite, got {height}")
    return start, goal, height, bezier.check_period(period), normal


def baseline_swing(start, goal, height: float, period: float, normal) -> ViaPointSwing:
    """The paper's baseline swing from ``start`` to ``goal`` (task coordinates) through the
    via point at ``height`` along ``normal``, zero velocity and acceleration at both ends."""
    start, goal, height, period, normal = check_swing_inputs(start, goal, height, period, normal)
    via = 0.5 * (start + goal) + height * normal
    v_via = (goal - start) / period
    v_via = v_via - (v_via @ normal) * normal  # the apex: no normal velocity
    zero = np.zeros_like(start)
    half = 0.5 * period
    coeffs = (_quintic(start, zero, zero, via, v_via, zero, half),
              _quintic(via, v_via, zero, goal, zero, zero, half))
    return ViaPointSwing(start, via, goal, period, coeffs)
