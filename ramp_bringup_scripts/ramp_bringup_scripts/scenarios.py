"""Scenarios: the paper's cases as YAML files (DESIGN.md's table), installed to
share/ramp_bringup_scripts/scenarios/, loaded and checked before anything starts.

A scenario's ``robot`` is a built-in's name or the path of a description's YAML (it ends in
``.yaml`` or ``.yml``), relative to the scenario file's folder; it is resolved and its
description loaded at load, so that a bad one fails before anything starts."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from ramp_msgs_py.share import share_dir
from ramp_planner.description import Description, DescriptionError, load_description
from ramp_planner.methods import check_method

PACKAGE = "ramp_bringup_scripts"
_KEYS = {"scenario", "robot", "method", "alpha", "timeout_s", "terrain", "planner", "sim"}


@dataclass(frozen=True)
class Scenario:
    name: str
    robot: str  # a built-in's name, or the absolute path of a description's YAML
    method: str
    alpha: float
    timeout_s: float  # simulated seconds before the run counts as a timeout
    planner: dict = field(default_factory=dict)  # planner node parameters
    sim: dict = field(default_factory=dict)  # sim_bridge node parameters
    path: Path | None = None
    # both nodes' ``terrain`` parameter: "" (flat), a terrain YAML's absolute path, or the
    # scenario's mapping inline (ramp_planner.terrain.load_terrain)
    terrain: str = ""
    # the robot's description, loaded from ``robot`` (None: not loaded, load_description(robot))
    description: Description | None = field(default=None, compare=False, repr=False)

    def robot_description(self) -> Description:
        return self.description if self.description is not None else load_description(
            self.robot)


def scenario_dir() -> Path:
    """The installed share/ramp_bringup_scripts/scenarios (or the source tree's)."""
    return share_dir(PACKAGE, "scenarios", Path(__file__).resolve().parent.parent / "scenarios")


def scenario_names() -> list[str]:
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def load_scenario(name_or_path: str) -> Scenario:
    """A scenario by name (see scenario_names) or from a YAML path; ValueError if it is bad."""
    return scenario_from_data(*scenario_data(name_or_path))


def scenario_data(name_or_path: str) -> tuple[dict, Path]:
    """A scenario's YAML mapping, as written, and its path (a sweep varies the mapping)."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = scenario_dir() / f"{name_or_path}.yaml"
        if not path.is_file():
            raise ValueError(f"unknown scenario {name_or_path!r}; scenarios: "
                             f"{', '.join(scenario_names())}")
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"{path}: cannot read: {exc}") from exc
    return data, path


def scenario_from_data(data, path: Path) -> Scenario:
    """A scenario from its mapping, ``path`` the file it is (or would be) read from: what
    its relative paths are relative to, and what errors name. ValueError if it is bad."""
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a scenario is a mapping")
    unknown = set(data) - _KEYS
    missing = {"scenario", "robot", "method", "alpha", "timeout_s"} - set(data)
    if unknown or missing:
        raise ValueError(f"{path}: " + "; ".join(
            ([f"unknown keys {sorted(unknown)}"] if unknown else [])
            + ([f"missing keys {sorted(missing)}"] if missing else [])))
    robot, description = _robot(path, data["robot"])
    try:
        check_method(data["method"])
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    alpha, timeout = _number(path, data, "alpha"), _number(path, data, "timeout_s")
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"{path}: alpha must lie in [0, 1], not {alpha}")
    if timeout <= 0.0:
        raise ValueError(f"{path}: timeout_s must be positive, not {timeout}")
    for section in ("planner", "sim"):
        if not isinstance(data.get(section, {}), dict):
            raise ValueError(f"{path}: {section} must be a mapping of parameters")
    return Scenario(str(data["scenario"]), robot, data["method"], alpha, timeout,
                    dict(data.get("planner") or {}), dict(data.get("sim") or {}), path,
                    terrain=_terrain(path, data.get("terrain"), description),
                    description=description)


def _terrain(path: Path, value, description: Description) -> str:
    """The scenario's terrain as the nodes take it (a mapping inline, or the absolute path of
    a YAML given relative to the scenario's folder), loaded here so that a bad one fails
    before anything starts."""
    from ramp_planner.terrain import TerrainError, load_terrain
    if value is None:
        return ""
    if isinstance(value, dict):
        text = yaml.safe_dump(value, default_flow_style=True, sort_keys=False).strip()
    elif isinstance(value, str) and value:
        text = str((path.parent / Path(value).expanduser()).resolve())
    else:
        raise ValueError(f"{path}: terrain must be a mapping (kind: flat | asteroid ...) or a "
                         f"terrain YAML's path, not {value!r}")
    try:
        terrain = load_terrain(text)
    except TerrainError as exc:
        raise ValueError(f"{path}: terrain: {exc}") from None
    if description.root_joint != "free_flyer" and terrain.source.get("kind") != "flat":
        raise ValueError(f"{path}: terrain: {description.name} holds a wall; only a flat "
                         "terrain applies to it")
    return text


def _robot(path: Path, value) -> tuple[str, Description]:
    """The scenario's robot as the nodes take it (a built-in's name, or the absolute path of a
    YAML given relative to the scenario's folder) and its description."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"{path}: robot must be a built-in's name or a description's YAML "
                         f"path, not {value!r}")
    robot = value
    if Path(value).suffix in (".yaml", ".yml"):
        robot = str((path.parent / Path(value).expanduser()).resolve())
        if not Path(robot).is_file():
            raise ValueError(f"{path}: robot {value!r}: no description file {robot}")
    try:
        return robot, load_description(robot)
    except (DescriptionError, OSError) as exc:
        raise ValueError(f"{path}: {exc}") from None


def _number(path: Path, data: dict, key: str) -> float:
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{path}: {key} must be a finite number, not {value!r}")
    return float(value)
