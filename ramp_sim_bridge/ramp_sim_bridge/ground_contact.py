"""Penalty contact of the robot with its ground where it does not grasp (ROS-free).

The points: every gripper that is not grasping (open or detached) and, on a legged robot
(one that stands on a terrain), each leg's knee, the origin of the joint that carries the
gripper: the upper end of the distal link (HubRobo's tibia), as Pinocchio places that joint
(data.oMi; its JOINT frame). A grasping gripper is held by its grasp's spring (``contact``)
instead. A point below the surface, at signed distance d < 0, gets a unilateral
spring-damper force along the surface's local normal n there:

    F = max(0, -k d - c (v . n)) n          (v the point's velocity)

the normal part of the grasp's compliant contact (the paper's Sec. III) with the same k and
c (``contact_stiffness``, ``contact_damping``): the compliance of one surface and one
gripper, and a physics step that ``simulator`` has checked stable for that spring and damper
at the lightest effective mass of any gripper (a knee, nearer the base, is heavier). The
max(0, ...) keeps the damper from pulling a leaving point back into the ground. Only the
points touch: a link between a knee and its gripper may cut through a bump of the ground
between them.

Friction (coefficient mu, ``ground_friction``; 0, the default, is none: a touching point
slides freely) is Coulomb's, with the stiction of a tangential spring: a point that
touches is tied to the surface point where it first touched (its anchor a) by the same
spring and damper across the normal,

    F_t = -k u - c v_t,   u = (p - a) - ((p - a) . n) n,   v_t = v - (v . n) n,

and where |F_t| would exceed mu |F_n| it slips: F_t is cut to mu |F_n| along itself and
the anchor moves so that the spring alone gives that (u = -F_t / k). A point that stops
touching forgets its anchor. So a point sticks (to within the spring's stretch) while the
force along the surface stays inside the friction cone, and slides on it otherwise, and
friction only ever takes energy out but what its spring holds (``energy``). The tangential
spring and damper are the normal ones: the same step is stable for them.

Culling, so that the common step (nothing touching) costs a fraction of a microsecond: a
height field is never higher than its ``max_height`` (a bound of its interpolation, so no
margin is needed), so a point above it cannot touch and is not queried: its height is
compared, nothing else. A point below it (a gripper about to land) is compared with the
bound over the grid cell under it (``HeightMap.cell_max_heights``) before the surface is
queried (some 30 us), so that only a point within the relief of its cell's stencil is. On a
plane the signed distance itself is as cheap as a height and is what is compared.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy import dot
from ramp_planner.ground import Plane


class Touch(NamedTuple):
    """The points below the surface this step: their rows, positions (k, 3), signed
    distances (k,, negative) and the surface's unit normals there (k, 3)."""

    index: list[int]
    points: np.ndarray
    distance: np.ndarray
    normal: np.ndarray


class GroundContact:
    """Penalty contacts of the m points whose placements are the rows of ``rows`` (m, 12),
    [rotation column-major, translation], refreshed in place by their owner
    (``dynamics.FloatingDynamics.rows``), with ``surface``.

    Each step ``touches()`` says which points are below the surface (mostly None), and
    ``forces(touch, velocities)`` their forces, into ``force`` (m, 3, world; zero off
    contact). ``exclude`` takes the points that have no part (the grasping grippers)."""

    def __init__(self, surface, labels, stiffness: float, damping: float, rows: np.ndarray,
                 friction: float = 0.0):
        self.surface = surface
        self.labels = tuple(labels)
        m = len(self.labels)
        if rows.shape != (m, 12):
            raise ValueError(f"{m} contact points need (m, 12) placement rows, not "
                             f"{rows.shape}")
        if not (math.isfinite(friction) and friction >= 0.0):
            raise ValueError(f"friction coefficient {friction}: must be finite and >= 0")
        self.rows = rows
        self.k, self.d, self.mu = float(stiffness), float(damping), float(friction)
        self.force = np.zeros((m, 3))
        self.touching = False
        # friction's anchors (world), where each touching point first touched (mu > 0)
        self.anchor = np.zeros((m, 3))
        self.anchored = np.zeros(m, dtype=bool)
        # what is compared with the limit: the height z (a view of the rows) for a height
        # field, the signed distance rows @ select for a plane
        self._plane = isinstance(surface, Plane)
        self._select = np.zeros(12)
        self._level = np.zeros(m)
        if self._plane:
            self._select[9:] = surface.unit
            self._limit = 0.0
        else:
            self._level = rows[:, 11]
            self._limit = float(surface.max_height)
        self._part = list(range(m))  # the points that take part
        self.version = 0  # counts the changes of the points that take part (bound())
        self._cells = None  # a height map's bound over each cell, and where its cells lie
        if hasattr(surface, "cell_max_heights"):
            self._cells = surface.cell_max_heights()
            self._cell_origin = surface.origin.tolist()
            self._cell_size = float(surface.resolution)
            self._last_cell = [self._cells.shape[1] - 1, self._cells.shape[0] - 1]

    def exclude(self, mask) -> None:
        """Points (the first len(mask) rows) that take no part, as a boolean mask: the
        grippers that grasp. The others take part again."""
        mask = [bool(x) for x in mask]
        self._part = [i for i in range(len(self.labels)) if i >= len(mask) or not mask[i]]
        self.anchored[[i for i, out in enumerate(mask) if out]] = False  # held by its grasp
        self.version += 1

    def bound(self) -> tuple[np.ndarray, float, np.ndarray]:
        """touches()'s first test: a point that takes part (mask, m) may touch only where
        its position . direction (3,) is below the limit; else nothing touches."""
        mask = np.zeros(len(self.labels))
        mask[self._part] = 1.0
        direction = self._select[9:] if self._plane else np.array([0.0, 0.0, 1.0])
        return direction.copy(), self._limit, mask

    def clear(self) -> None:
        """Nothing touches (a step that the first test cleared, evaluated elsewhere)."""
        if self.touching:
            self._clear()

    def touches(self) -> Touch | None:
        """The points below the surface now (None if none: then ``force`` is zero)."""
        part, limit = self._part, self._limit
        if self._plane:
            dot(self.rows, self._select, out=self._level)
        levels = self._level.tolist()
        if not part or min([levels[i] for i in part]) >= limit:
            if self.touching:
                self._clear()
            return None
        near = [i for i in part if levels[i] < limit]
        if self._cells is not None:
            near = [i for i in near if levels[i] < self._cell_bound(i)]
            if not near:
                if self.touching:
                    self._clear()
                return None
        points = self.rows[near, 9:]
        d, n = self.surface.distance_normal(points)
        inside = np.flatnonzero(d < 0.0)
        if not len(inside):
            if self.touching:
                self._clear()
            return None
        return Touch([near[i] for i in inside], points[inside], d[inside], n[inside])

    def _cell_bound(self, i: int) -> float:
        """The surface's bound over the cell under point i (the edge cell's outside)."""
        x, y = self.rows[i, 9:11].tolist()
        (ox, oy), size, (last_i, last_j) = self._cell_origin, self._cell_size, self._last_cell
        ci = min(max(int((x - ox) / size), 0), last_i) if x > ox else 0
        cj = min(max(int((y - oy) / size), 0), last_j) if y > oy else 0
        return self._cells.item(cj, ci)

    def forces(self, touch: Touch, velocities: np.ndarray) -> np.ndarray:
        """The penalty forces (k, 3, world) of ``touch`` at the points' velocities (k, 3),
        also written into ``force``."""
        n = touch.normal
        approach = np.einsum("ij,ij->i", velocities, n)
        magnitude = np.maximum(0.0, -self.k * touch.distance - self.d * approach)
        f = magnitude[:, None] * n
        if self.mu > 0.0:
            f += self._friction(touch, velocities, approach, magnitude)
        self.force[:] = 0.0
        self.force[touch.index] = f
        self.touching = True
        return f

    def _friction(self, touch: Touch, velocities, approach, normal_force) -> np.ndarray:
        """The friction forces (k, 3) of ``touch`` (the module's docstring), moving the
        anchors of the points that slip; the points that no longer touch forget theirs."""
        index, n, p = touch.index, touch.normal, touch.points
        new = ~self.anchored[index]
        self.anchored[:] = False
        self.anchored[index] = True
        anchor = self.anchor[index]
        anchor[new] = p[new]  # where it first touched
        u = p - anchor
        u -= np.einsum("ij,ij->i", u, n)[:, None] * n
        v_t = velocities - approach[:, None] * n
        f_t = -self.k * u - self.d * v_t
        size = np.sqrt(np.einsum("ij,ij->i", f_t, f_t))
        cap = self.mu * normal_force
        slip = size > cap
        if slip.any():
            f_t[slip] *= (cap[slip] / size[slip])[:, None]
            anchor[slip] = p[slip] + f_t[slip] / self.k  # the spring alone gives the cap
        self.anchor[index] = anchor
        return f_t

    def rest_point(self, row: int, p) -> np.ndarray:
        """Where the ground's springs on point ``row`` at ``p`` (3,) are relaxed: p moved out
        along the normal by its depth, if it is below the surface, and back across the
        normal by its friction tie's stretch u, if it is tied. k (rest - p) is their force
        at p (the dampers' aside), and 1/2 k |rest - p|^2 their energy: a grasp anchored
        there takes both over (contact.ContactSet.grasp)."""
        p = np.array(p, dtype=float)
        d, n = self.surface.distance_normal(p[None])
        d, n = float(d[0]), n[0]
        if d >= 0.0:
            return p
        rest = p - d * n
        if self.anchored[row]:
            u = p - self.anchor[row]
            rest -= u - (u @ n) * n
        return rest

    def energy(self) -> float:
        """The penalty springs' energy (J), 1/2 k d^2 over the points below the surface (the
        spring's potential: exact on a plane; on a height field to first order in the
        slope's change over the depth, as the distance is), and friction's, 1/2 k |u|^2
        over the anchored points."""
        if not self._part:
            return 0.0
        d = self.surface.distance(self.rows[self._part, 9:])
        normal = 0.5 * self.k * float(np.sum(np.minimum(d, 0.0) ** 2))
        if not self.anchored.any():
            return normal
        tied = np.flatnonzero(self.anchored)
        u = self.rows[tied, 9:] - self.anchor[tied]
        n = self.surface.distance_normal(self.rows[tied, 9:])[1]
        u -= np.einsum("ij,ij->i", u, n)[:, None] * n
        return normal + 0.5 * self.k * float(np.sum(u * u))  # and friction's springs'

    def _clear(self) -> None:
        self.force[:] = 0.0
        self.touching = False
        self.anchored[:] = False
