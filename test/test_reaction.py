"""The reaction monitor: tension sign, margins, verdicts, bad input."""
import numpy as np
import pytest

from ramp_planner.reaction import GripperReading, ReactionMonitor, Verdict, tension

UP = np.array([0.0, 0.0, 1.0])


def reading(limb, fz, grasping=True, detached=False, fx=0.0):
    return GripperReading(limb, 0.0, np.array([fx, 0.0, fz]), grasping, detached)


def test_tension_is_the_surface_pulling_the_robot_down():
    assert tension(np.array([0.3, 0.0, -0.5]), UP) == pytest.approx(0.5)
    assert tension(np.array([0.0, 0.0, 2.0]), UP) == 0.0  # pushing: no tension
    assert tension(np.array([0.0, -0.7, 0.0]), np.array([0.0, 1.0, 0.0])) == pytest.approx(0.7)


def test_margins_and_verdicts():
    mon = ReactionMonitor(holding_force=0.9, safety_fraction=0.6, normal=UP)
    readings = [reading("lf", -0.45), reading("lh", 0.2), reading("rf", -0.6, grasping=False)]
    margins = {m.limb: m for m in mon.margins(readings)}
    assert set(margins) == {"lf", "lh"}  # only grasping grippers have a margin
    assert margins["lf"].margin_N == pytest.approx(0.45) and margins["lf"].fraction == 0.5
    assert mon.verdict(readings, {"lf", "lh"}) is Verdict.OK
    readings.append(reading("rh", -0.55))  # 0.61 of the holding force
    assert mon.verdict(readings, {"lf", "lh", "rh"}) is Verdict.CAUTION
    assert mon.verdict(readings, {"lf", "lh"}) is Verdict.OK  # rh swings: not a support
    readings.append(reading("lh", 0.0, grasping=False, detached=True))
    assert mon.verdict(readings, {"lf", "lh"}) is Verdict.DETACHED


@pytest.mark.parametrize("kwargs,message", [
    ({"holding_force": 0.0}, "holding_force must be positive"),
    ({"safety_fraction": 1.5}, "safety_fraction must lie"),
    ({"normal": [0.0, 0.0, 2.0]}, "unit 3-vector"),
])
def test_bad_parameters(kwargs, message):
    args = {"holding_force": 0.9, "safety_fraction": 0.6, "normal": UP} | kwargs
    with pytest.raises(ValueError, match=message):
        ReactionMonitor(**args)


def test_nan_wrench_is_refused():
    mon = ReactionMonitor(0.9, 0.6, UP)
    with pytest.raises(ValueError, match="gripper lf: force"):
        mon.margins([reading("lf", float("nan"))])
