"""report: plots and comparison tables from run folders, made from bags and summaries only.

    ros2 run ramp_bringup_scripts report RUN_DIR [RUN_DIR ...] --out DIR

Per run (in ``RUN_DIR/report/``): force and moment time histories of every gripper while it
grasps, and snapshots of the robot at several instants with the swing paths in blue and the
base path in pink (the paper's Figs. 2 and 4). Across runs (in ``--out``): ``report.md`` with
the legged robots' table (robots without a bolted limb, any number of legs: outcome,
distance, maximum tension against the holding force, first detachment) and, per robot with a
limb bolted to a force/torque sensor (the paper's dual-arm experiment), per set of cases its
table (maximum and mean reactions at the sensor relative to BL, base attitude change), the
same over the swing alone, the sensor's force and moment histories (Fig. 5) and the relative
maxima and means (Fig. 6). Every robot is the one
rebuilt from its run's bag (rundata.py).
"""
from __future__ import annotations

import argparse
import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from ramp_msgs_py.naming import BASE_FRAME  # noqa: E402

from .rundata import RunData, load_run  # noqa: E402
from .summary import grasp_samples, holding_force, summarize  # noqa: E402
from .transforms import LinkTree  # noqa: E402

SWING_COLOR, BASE_COLOR = "tab:blue", "hotpink"
# The paper's Fig. 5 colours, and ours for the constrained distribution.
CASE_COLORS = {"bl": "red", "lrst": "gold", "pmd": "tab:blue", "fmd": "purple", "qp": "green"}


def case_of(scenario: str) -> str:
    return scenario.rsplit("_", 1)[-1] if scenario else "?"


# --- per run -------------------------------------------------------------------------------

def history_plot(run: RunData, holding: float | None, path: Path,
                 holding_label: str = "holding force") -> None:
    """|F|, |M| and the tension of every gripper while it grasps (along its grasp's own
    normal: RunData.grasp_normals)."""
    up = run.robot_model.surface_normal
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    for limb in run.limbs:
        f, m, normals = run.force[limb], run.moment[limb], run.grasp_normals(limb)
        mask = np.array([run.grasping_at(limb, t) for t in f.t], dtype=bool)
        if not mask.any():
            continue
        t = f.t[mask]
        n = np.array([up if normals.at(tk) is None else normals.at(tk) for tk in t])
        axes[0].plot(t, np.linalg.norm(f.values[mask], axis=1), label=limb)
        axes[1].plot(t, np.linalg.norm(m.values[mask], axis=1), label=limb)
        axes[2].plot(t, np.maximum(0.0, -np.einsum("ij,ij->i", f.values[mask], n)), label=limb)
    if holding:
        axes[2].axhline(holding, color="k", ls="--", lw=1, label=holding_label)
    axes[0].set_ylabel("|force| [N]")
    axes[1].set_ylabel("|moment| [N m]")
    axes[2].set_ylabel("tension [N]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{run.identity.get('scenario', run.robot)}: reactions on grasping grippers")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _base_outline(robot) -> np.ndarray:
    """The base_link's visual box in the base frame (a closed polygon in x-y), from the URDF."""
    box = ET.fromstring(robot.urdf_xml).find("./link[@name='base_link']/visual/geometry/box")
    sx, sy, _ = (float(v) for v in box.get("size").split())
    return np.array([[sx, sy], [-sx, sy], [-sx, -sy], [sx, -sy], [sx, sy]]) / 2


def robot_lines(robot, q: np.ndarray, data) -> tuple[list[np.ndarray], np.ndarray]:
    """World points of each limb (joint 1, 2, 3, gripper) and the base outline at q."""
    pin.framesForwardKinematics(robot.model, data, q)
    limbs = []
    for chain in robot.limbs.values():
        pts = [data.oMi[j].translation.copy() for j in chain.joint_ids]
        pts.append(data.oMf[chain.frame_id].translation.copy())
        limbs.append(np.array(pts))
    base = robot.base_placement(q)
    outline = np.array([base.act(np.array([x, y, 0.0])) for x, y in _base_outline(robot)])
    return limbs, outline


class _TfRobot:
    """The robot drawn from a run's transforms (RunData.tf, what the bag's 3D view shows):
    each limb's joint frames (its joints' child links) and gripper link, the base outline."""

    def __init__(self, robot, tf):
        children = LinkTree(robot.urdf_xml).child_of
        self.limbs = [[children[j] for j in chain.joint_names] + [chain.gripper_frame]
                      for chain in robot.limbs.values()]
        self.grippers = [chain.gripper_frame for chain in robot.limbs.values()]
        self.outline = _base_outline(robot)
        self.tf = tf

    def _at(self, frame: str, t: float):
        return self.tf.lookup(frame, int(round(t * 1e9)))

    def lines(self, t: float):
        """robot_lines at log time t from the transforms; None before they cover the robot."""
        limbs = [[self._at(link, t) for link in links] for links in self.limbs]
        base = self._at(BASE_FRAME, t)
        if base is None or any(p is None for links in limbs for p in links):
            return None
        return ([np.array([p.translation for p in links]) for links in limbs],
                np.array([base.act(np.array([x, y, 0.0])) for x, y in self.outline]))

    def points(self, t: float, frames) -> np.ndarray | None:
        """World positions of ``frames`` at t (NaN where not covered)."""
        out = []
        for frame in frames:
            p = self._at(frame, t)
            out.append(p.translation if p is not None else np.full(3, np.nan))
        return np.array(out)


def _points(robot, q: np.ndarray, data) -> np.ndarray:
    """Every point robot_lines draws at q, (n, 3)."""
    limbs, outline = robot_lines(robot, q, data)
    return np.vstack(limbs + [outline])


def _reach(robot, data) -> tuple[float, float]:
    """How far the stance's limbs and base reach across the surface from the base, and off the
    surface (the snapshots' scale)."""
    q = robot.stance_q()
    points, normal = _points(robot, q, data), robot.surface_normal
    rel = points - robot.base_placement(q).translation
    across = np.linalg.norm(rel - np.outer(rel @ normal, normal), axis=1).max()
    return float(across), float((points @ normal).max())


def snapshots_plot(run: RunData, path: Path, count: int = 6) -> None:
    """The robot at ``count`` instants, swing paths (blue) and base path (pink) up to each,
    drawn from the run's transforms (what its bag's /tf gives a 3D view)."""
    robot = run.robot_model
    data = robot.new_data()
    across, off = _reach(robot, data)
    t_all = run.joints.t
    if t_all.size == 0:
        return
    drawn_robot = _TfRobot(robot, run.tf)
    instants = np.linspace(t_all[0], t_all[-1], count)
    # gripper paths: every joint-state sample, the grippers that are not grasping then
    grippers = np.array([drawn_robot.points(t, drawn_robot.grippers) for t in t_all])
    base = np.array([drawn_robot.points(t, [BASE_FRAME])[0] for t in t_all])
    if not np.isfinite(base).any():  # transforms that never place the robot: no figure
        return
    swinging = np.array([[not run.grasping_at(limb, t) for limb in run.limbs] for t in t_all])
    planar = robot.root == "planar"
    shown = [drawn_robot.lines(t) for t in instants]
    if planar:  # every instant's robot and the paths, with a margin
        drawn = np.vstack([grippers.reshape(-1, 3), base]
                          + [np.vstack(lines[0] + [lines[1]]) for lines in shown if lines])
        low, high = np.nanmin(drawn, axis=0) - 0.25 * across, \
            np.nanmax(drawn, axis=0) + 0.25 * across
    fig = plt.figure(figsize=(4.2 * 3, 3.6 * ((count + 2) // 3)))
    for k, (t, lines) in enumerate(zip(instants, shown)):
        ax = fig.add_subplot((count + 2) // 3, 3, k + 1, **({} if planar else {"projection": "3d"}))
        upto = (t_all <= t + 1e-9) & np.isfinite(base[:, 0])
        limbs, outline = lines if lines is not None else ([], np.zeros((0, 3)))
        dims = (0, 1) if planar else (0, 1, 2)
        for j in range(len(robot.limbs)):
            sel = upto & swinging[:, j]
            if sel.any():
                ax.plot(*(grippers[sel, j, d] for d in dims), ".", color=SWING_COLOR, ms=1.5)
        ax.plot(*(base[upto, d] for d in dims), color=BASE_COLOR, lw=2)
        for pts in limbs:
            ax.plot(*(pts[:, d] for d in dims), "-o", color="0.25", ms=2.5, lw=1.5)
        ax.plot(*(outline[:, d] for d in dims), color="0.1", lw=1.5)
        if planar:
            ax.axhline(0.0, color="0.6", lw=3)  # the wall the grippers hold
            ax.set_aspect("equal")
            ax.set_xlim(low[0], high[0])
            ax.set_ylim(min(low[1], -0.1 * across), high[1])
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
        else:
            span, top = 1.55 * across, 1.4 * off
            centre = base[upto][-1] if upto.any() else np.nanmean(base, axis=0)
            ax.set_xlim(centre[0] - span, centre[0] + span)
            ax.set_ylim(centre[1] - span, centre[1] + span)
            # the run's terrain under the view (flat: a plate at z = 0), 41 x 41 samples
            gx, gy = np.meshgrid(*(np.linspace(c - span, c + span, 41) for c in centre[:2]))
            gz = run.terrain.height(np.column_stack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
            bottom = min(0.0, float(gz.min()))
            ax.set_zlim(bottom, bottom + top)
            ax.set_box_aspect((1.0, 1.0, top / (2 * span)))  # true proportions
            ax.plot_surface(gx, gy, gz, color="0.8", alpha=0.6, linewidth=0)
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            ax.set_zlabel("z [m]")
            ax.view_init(elev=25, azim=-70)
        ax.set_title(f"t = {t:.1f} s", fontsize=9)
    fig.suptitle(f"{run.identity.get('scenario', run.robot)}: swing paths (blue), base path (pink)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_report(run_dir: Path) -> dict:
    """Write RUN_DIR/report/*.png; returns the run's summary (summary.json, else computed)."""
    run_dir = Path(run_dir)
    summary_path = run_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() \
        else summarize(run_dir / "bag")
    run = load_run(run_dir / "bag")
    out = run_dir / "report"
    out.mkdir(exist_ok=True)
    holding = holding_force(run)
    history_plot(run, holding.newton, out / "reactions.png",
                 f"holding force ({holding.source})")
    snapshots_plot(run, out / "snapshots.png")
    return summary


# --- across runs ---------------------------------------------------------------------------

def _fmt(x, digits=3):
    return "-" if x is None else (f"{x:.{digits}g}" if isinstance(x, float) else str(x))


def legged_table(summaries: list[dict], runs: dict[str, RunData]) -> str:
    """One row per run of a legged robot (any number of legs): the tension against its run's
    holding force (the scenario's, else its description's weakest gripper's)."""
    # the tension is that of the published wrench samples; a detachment's own pull (the
    # simulator's, at its physics rate) goes with the detachment
    rows = ["| scenario | robot | legs | method | alpha | outcome | distance [m] | "
            "max tension [N] | holding [N] | tension / holding | first detachment (its pull) | "
            "min manipulability |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        run = runs[s["scenario"]]
        holding = holding_force(run)
        det = s.get("detachments") or []
        first = "none"
        if det:
            pull = det[0].get("pull_N")
            first = f"{det[0]['limb']} at {det[0]['t']:.2f} s" + (
                f" ({pull:.3f} N)" if isinstance(pull, (int, float)) else "")
        ratio = s["max_pull_N"] / holding.newton if holding.newton else None
        weakest = "" if holding.source == "scenario" else " (weakest gripper)"
        rows.append(f"| {s['scenario']} | {run.robot} | {len(run.limbs)} | {s['method']} | "
                    f"{_fmt(s['alpha'])} | {s['outcome']} | {s['distance_advanced_m']:.3f} | "
                    f"{s['max_pull_N']:.3f} | {_fmt(holding.newton)}{weakest} | {_fmt(ratio)} | "
                    f"{first} | {_fmt(s['min_manipulability'])} |")
    return "\n".join(rows)


# What the paper reports of each dual-arm case (its Sec. IV-B and Figs. 5-6): targets beside
# ours, never inputs to them.
PAPER_DUAL_ARM = {
    "bl": "1 (the reference)",
    "lrst": "below BL",
    "pmd": "below LRST; attitude about 11 deg",
    "fmd": "max F and M about 0.4 of BL, means about 0.25; attitude about 21 deg",
}


def dual_arm_table(summaries: list[dict]) -> str:
    base = next((s for s in summaries if case_of(s["scenario"]) == "bl"), None)
    rows = ["| scenario | outcome | max F [N] | mean F [N] | max M [N m] | mean M [N m] | "
            "max F / BL | mean F / BL | max M / BL | mean M / BL | attitude [deg] | "
            "the paper |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        rel = [(s[k] / base[k] if base and base[k] else None)
               for k in ("max_grf_N", "mean_grf_N", "max_grm_Nm", "mean_grm_Nm")]
        rows.append(f"| {s['scenario']} | {s['outcome']} | {s['max_grf_N']:.3f} | "
                    f"{s['mean_grf_N']:.3f} | "
                    f"{s['max_grm_Nm']:.3f} | {s['mean_grm_Nm']:.3f} | "
                    + " | ".join(_fmt(r) for r in rel)
                    + f" | {s['max_base_attitude_deg']:.1f} | "
                    + PAPER_DUAL_ARM.get(case_of(s["scenario"]), "(not in the paper)") + " |")
    return "\n".join(rows)


def swing_reactions(run: RunData) -> dict[str, float] | None:
    """The bolted limbs' max and mean |F| and |M| over the swing alone: from the step's start
    (its first phase's t0) to the stepping limb's grasp. After the grasp both arms hold the
    surface, a closed chain whose controllers' setpoints disagree with it by the step's
    tracking error: its transient is the grasp's, not the swing's. None: no grasp ends a
    phase in the bag."""
    phase = next((e for e in run.events if e["kind"] == "phase_start" and "t0" in e), None)
    if phase is None:
        return None
    start = float(phase["t0"])
    end = next((float(e["t"]) for e in run.events if e["kind"] == "grasped"
                and e.get("limb") == phase.get("limb") and float(e["t"]) > start), None)
    if end is None:
        return None
    sensed = grasp_samples(run, start, end, run.description.bolted)
    if not len(sensed):
        return None
    return {"max_grf_N": float(sensed[:, 0].max()), "mean_grf_N": float(sensed[:, 0].mean()),
            "max_grm_Nm": float(sensed[:, 1].max()), "mean_grm_Nm": float(sensed[:, 1].mean())}


def swing_table(summaries: list[dict], runs: dict[str, RunData]) -> str | None:
    """The set's ratios to its BL over the swing alone (swing_reactions); None where BL has
    none."""
    figures = {s["scenario"]: swing_reactions(runs[s["scenario"]]) for s in summaries}
    base = next((figures[s["scenario"]] for s in summaries if case_of(s["scenario"]) == "bl"),
                None)
    if base is None:
        return None
    keys = ("max_grf_N", "mean_grf_N", "max_grm_Nm", "mean_grm_Nm")
    rows = ["| scenario | max F [N] | mean F [N] | max M [N m] | mean M [N m] | max F / BL | "
            "mean F / BL | max M / BL | mean M / BL |", "|---|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        f = figures[s["scenario"]]
        if f is None:
            rows.append(f"| {s['scenario']} | (no grasp ends its step) |" + " |" * 7)
            continue
        rows.append(f"| {s['scenario']} | " + " | ".join(f"{f[k]:.3f}" for k in keys) + " | "
                    + " | ".join(_fmt(f[k] / base[k] if base[k] else None) for k in keys)
                    + " |")
    return "\n".join(rows)


FIG5_LEAD_S = 0.5  # Fig. 5 starts this long before the step, as the paper's does


def sensor_histories(runs: dict[str, RunData], path: Path) -> None:
    """Fig. 5: the force and moment the bolted limb's F/T sensor measures, every case, from
    half a second before its step."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    limbs = sorted({limb for run in runs.values() for limb in run.description.bolted})
    for name, run in runs.items():
        color = CASE_COLORS.get(case_of(name))
        limb = run.description.bolted[0]
        f, m = run.force[limb], run.moment[limb]
        # every case from the start of its step (start-up takes each run its own time)
        start = next((float(e["t0"]) for e in run.events
                      if e["kind"] == "phase_start" and "t0" in e),
                     float(f.t[0]) if f.t.size else 0.0)
        fk, mk = f.t >= start - FIG5_LEAD_S, m.t >= start - FIG5_LEAD_S
        axes[0].plot(f.t[fk] - start, np.linalg.norm(f.values[fk], axis=1), color=color,
                     label=name)
        axes[1].plot(m.t[mk] - start, np.linalg.norm(m.values[mk], axis=1), color=color,
                     label=name)
    axes[0].set_ylabel(f"|force| at the {'/'.join(limbs)} limb [N]")
    axes[1].set_ylabel(f"|moment| at the {'/'.join(limbs)} limb [N m]")
    for ax in axes:
        ax.set_xlabel("time from the step's start [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def relative_bars(summaries: list[dict], path: Path) -> None:
    """Fig. 6: maximum and mean reactions relative to BL."""
    base = next((s for s in summaries if case_of(s["scenario"]) == "bl"), None)
    if base is None:
        return
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    names = [s["scenario"] for s in summaries]
    x = np.arange(len(names))
    for ax, stat in zip(axes, ("max", "mean")):
        done = [s["outcome"] == "success" for s in summaries]
        fr = [s[f"{stat}_grf_N"] / base[f"{stat}_grf_N"] if base[f"{stat}_grf_N"] and ok
              else 0.0 for s, ok in zip(summaries, done)]
        mr = [s[f"{stat}_grm_Nm"] / base[f"{stat}_grm_Nm"] if base[f"{stat}_grm_Nm"] and ok
              else 0.0 for s, ok in zip(summaries, done)]
        ax.bar(x - 0.2, fr, 0.4, label="force")
        ax.bar(x + 0.2, mr, 0.4, label="moment")
        # a case that did not complete its step has no bars, only its outcome
        ax.set_xticks(x, [s["scenario"].removeprefix(f"{s['robot']}_")
                          + ("" if s["outcome"] == "success" else f"\n({s['outcome']})")
                          for s in summaries])
        ax.set_ylabel(f"{stat} reaction relative to BL")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def compare(run_dirs: list[Path], out: Path) -> tuple[Path, list[str]]:
    """report.md and the cross-run figures for the given run folders: its path, and the
    problems of their bags (``damage``)."""
    out.mkdir(parents=True, exist_ok=True)
    summaries, runs = [], {}
    for d in run_dirs:
        s = run_report(d)
        summaries.append(s)
        runs[s["scenario"]] = load_run(Path(d) / "bag")
    lines = ["# RAMP runs", ""]
    legged = [s for s in summaries if not runs[s["scenario"]].description.bolted]
    if legged:
        lines += ["## Legged robots (every grasping gripper; HubRobo on the asteroid is the "
                  "paper's quadruped)", "", legged_table(legged, runs), ""]
    for name, group in _by_set([s for s in summaries if s not in legged]).items():
        bolted = runs[group[0]["scenario"]].description.bolted
        lines += [f"## {name}: the F/T sensor of its bolted limb {', '.join(bolted)} (the "
                  "paper's dual-arm air-floating robot's measurement)", "",
                  dual_arm_table(group), ""]
        alone = swing_table(group, runs)
        if alone:
            lines += ["Over the swing alone, from the step's start to the swing gripper's grasp "
                      "(without the grasp's transient):", "", alone, ""]
        lines += [f"![Fig. 5]({name}_reactions.png)", "", f"![Fig. 6]({name}_relative.png)", ""]
        sensor_histories({s["scenario"]: runs[s["scenario"]] for s in group},
                         out / f"{name}_reactions.png")
        relative_bars(group, out / f"{name}_relative.png")
    for s in summaries:
        lines.append(f"- {s['scenario']}: {Path(run_dirs[summaries.index(s)]) / 'report'}")
    damaged = damage(summaries)
    if damaged:
        lines += ["", "## Damaged bags", "",
                  "Their figures cover what could be read; an outcome `incomplete` means the "
                  "bag ends before the run did.", ""] + [f"- {line}" for line in damaged]
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path, damaged


def _by_set(summaries: list[dict]) -> dict[str, list[dict]]:
    """The runs of one set of cases: their scenario names without the case (``dual_arm_pmd``
    is case ``pmd`` of ``dual_arm``, ``dual_arm_hw_pmd`` of ``dual_arm_hw``), each set
    compared with its own BL, in the paper's order of the cases (BL, LRST, PMD, FMD)."""
    out: dict[str, list[dict]] = {}
    for s in summaries:
        out.setdefault(s["scenario"].rsplit("_", 1)[0], []).append(s)
    order = list(PAPER_DUAL_ARM)  # the paper's order of its cases, ours after them
    for group in out.values():
        group.sort(key=lambda s: (order.index(case_of(s["scenario"]))
                                  if case_of(s["scenario"]) in order else len(order),
                                  s["scenario"]))
    return out


def damage(summaries: list[dict]) -> list[str]:
    """One line per problem of the runs' bags (read around, or not finalised)."""
    out = []
    for s in summaries:
        if not s.get("bag_complete", True):
            out.append(f"{s['scenario']}: the recorder did not finalise the bag (killed, or out "
                       "of disk)")
        out += [f"{s['scenario']}: {e}" for e in s.get("bag_errors", [])]
    return out


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog="ramp-report", description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="run folders (each with bag/)")
    parser.add_argument("--out", default="runs/report", help="folder for report.md and figures")
    argv = sys.argv[1:] if args is None else args
    opts, _ = parser.parse_known_args(argv)  # ros2 run may append ROS arguments
    try:
        path, problems = compare([Path(r) for r in opts.runs], Path(opts.out))
    except (FileNotFoundError, ValueError, KeyError) as exc:
        print(f"ramp-report: {exc}", file=sys.stderr)
        return 2
    print(path.read_text())
    for line in problems:  # the figures stand, read around the damage; the caller must know
        print(f"ramp-report: warning: {line}", file=sys.stderr)
    return 3 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
