"""Foxglove layouts for a robot's run bags (``layouts/<robot>.json``, installed to
``share/ramp_bringup_scripts/layouts/``), written from the robot's description:

    python -m ramp_bringup_scripts.foxglove [--robot NAME|YAML ...] [--out DIR]

A layout holds a 3D panel (the robot from ``/robot_description`` placed by ``/tf``, the
planned paths and reaction arrows of ``/ramp/markers``, the terrain's mesh), one plot per
gripper of its pull (the surface's force on the robot along the surface's nominal normal,
negated: tension is positive) with the holding force in the series' name and the axis ending
at 1.5 times it, the ``/ramp/events`` log, and the base attitude (odom's quaternion). Only
topics of DESIGN.md that every run bag of the robot has.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ramp_msgs_py import topics
from ramp_msgs_py.naming import BASE_FRAME

_AXES = "xyz"


def _pull_path(limb: str, normal) -> str:
    """The message path of a gripper's pull along a normal that is one of the world axes
    (the built-in robots'; the rough asteroid's grasps tilt it by their slope): the force
    component, negated by Foxglove's ``@negative`` modifier where the normal points up it."""
    axis = max(range(3), key=lambda i: abs(normal[i]))
    path = f"/{topics.gripper_wrench(limb)}.wrench.force.{_AXES[axis]}"
    return path + (".@negative" if normal[axis] > 0 else "")


def layout(description) -> dict:
    """The layout of a robot (a ramp_planner Description)."""
    limbs = [c.name for c in description.limbs]
    panels, plots = {}, []
    panels["3D!robot"] = {
        "followTf": BASE_FRAME, "followMode": "follow-position",
        "scene": {"transforms": {"showLabel": False, "axisScale": 0.5}},
        "transforms": {}, "imageMode": {},
        "topics": {f"/{topics.MARKERS}": {"visible": True},
                   f"/{topics.TERRAIN_MARKER}": {"visible": True}},
        "layers": {"grid": {"layerId": "foxglove.Grid", "visible": True, "frameId": "world",
                            "size": 2, "divisions": 20, "order": 1},
                   "robot": {"layerId": "foxglove.Urdf", "sourceType": "topic",
                             "topic": f"/{topics.ROBOT_DESCRIPTION}", "visible": True,
                             "order": 2}},
        "cameraState": {"distance": 1.2, "perspective": True, "phi": 55, "thetaOffset": 35,
                        "target": [0, 0, 0], "targetOffset": [0, 0, 0],
                        "targetOrientation": [0, 0, 0, 1], "fovy": 45, "near": 0.01,
                        "far": 100}}
    for limb in limbs:
        holding = description.grippers[limb].holding_force
        key = f"Plot!pull_{limb}"
        panels[key] = {
            "title": f"{limb}: pull [N] against the holding force {holding:g} N",
            "paths": [{"value": _pull_path(limb, description.surface_normal), "enabled": True,
                       "timestampMethod": "receiveTime",
                       "label": f"{limb} pull (holds {holding:g} N)"}],
            "maxYValue": 1.5 * holding, "showLegend": True, "legendDisplay": "floating",
            "xAxisVal": "timestamp"}
        plots.append(key)
    panels["RawMessages!events"] = {"topicPath": f"/{topics.EVENTS}", "diffEnabled": False,
                                    "expansion": "all"}
    odom = f"/{topics.ODOM}.pose.pose.orientation"
    panels["Plot!attitude"] = {
        "title": "base attitude: odom quaternion x, y, z (half the angle, rad, when small)",
        "paths": [{"value": f"{odom}.{c}", "enabled": True, "timestampMethod": "receiveTime",
                   "label": f"q{c}"} for c in _AXES],
        "showLegend": True, "xAxisVal": "timestamp"}
    return {"configById": panels, "globalVariables": {}, "userNodes": {},
            "playbackConfig": {"speed": 1.0},
            "layout": {"direction": "row", "splitPercentage": 55, "first": "3D!robot",
                       "second": {"direction": "column", "splitPercentage": 60,
                                  "first": _stack(plots + ["Plot!attitude"]),
                                  "second": "RawMessages!events"}}}


def _stack(keys: list[str]):
    """Panels one above the other, equal heights (Foxglove's binary split tree)."""
    if len(keys) == 1:
        return keys[0]
    return {"direction": "column", "splitPercentage": 100.0 / len(keys),
            "first": keys[0], "second": _stack(keys[1:])}


def layout_topics(data) -> set[str]:
    """Every topic a layout names: its panels' message paths, topic fields and keys."""
    found = set()

    def visit(value, key=None):
        if isinstance(value, dict):
            for k, v in value.items():
                if isinstance(k, str) and k.startswith("/"):
                    found.add(k)
                visit(v, k)
        elif isinstance(value, list):
            for v in value:
                visit(v, key)
        elif isinstance(value, str) and value.startswith("/") and key in (
                "value", "topic", "topicPath"):
            found.add(value.split(".", 1)[0])
    visit(data)
    return found


def main(args=None) -> int:
    from ramp_planner.description import builtin_names, load_description
    parser = argparse.ArgumentParser(prog="ramp-foxglove", description=__doc__.splitlines()[0])
    parser.add_argument("--robot", nargs="*", default=None, metavar="NAME|YAML",
                        help="built-in robots or descriptions' YAML (default: the built-ins)")
    parser.add_argument("--out", default="layouts", help="directory for <robot>.json")
    opts = parser.parse_args(sys.argv[1:] if args is None else args)
    out = Path(opts.out)
    out.mkdir(parents=True, exist_ok=True)
    for robot in opts.robot or builtin_names():
        description = load_description(robot)
        path = out / f"{description.name}.json"
        path.write_text(json.dumps(layout(description), indent=2) + "\n")
        print(f"ramp-foxglove: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
