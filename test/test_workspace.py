"""The workspace installs as ROS 2 packages: ament_index resolves them as `ros2 run` does, and
colcon builds them the way a ROS 2 Jazzy install would."""
import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("ramp_msgs_py", "ramp_planner", "ramp_sim_bridge", "ramp_bringup_scripts")
# package -> executables `ros2 run` must find (they arrive with the issues that build them)
EXECUTABLES = {"ramp_planner": ("describe", "planner"), "ramp_sim_bridge": ("sim_bridge",),
               "ramp_bringup_scripts": ("bag", "record", "replay", "report", "run_scenario")}
# the command-line tools among them answer --help (nodes are run by their own tests over DDS)
TOOLS = (("ramp_planner", "describe"), ("ramp_bringup_scripts", "record"),
         ("ramp_bringup_scripts", "replay"), ("ramp_bringup_scripts", "report"),
         ("ramp_bringup_scripts", "run_scenario"), ("ramp_bringup_scripts", "bag"))


def ros2_run_path(package: str, executable: str) -> Path:
    """What `ros2 run` executes: <prefix>/lib/<package>/<executable>, prefix from ament_index."""
    return Path(get_package_prefix(package)) / "lib" / package / executable


@pytest.mark.parametrize("package", PACKAGES)
def test_package_is_a_format_3_ament_python_package(package):
    root = ET.parse(REPO / package / "package.xml").getroot()
    assert root.get("format") == "3"
    assert root.findtext("name") == package
    assert root.find("export").findtext("build_type") == "ament_python"
    assert (REPO / package / "resource" / package).is_file()
    installed = Path(get_package_share_directory(package)) / "package.xml"
    assert installed.read_text() == (REPO / package / "package.xml").read_text()


@pytest.mark.parametrize("package", PACKAGES)
def test_declared_package_dependencies_resolve(package):
    root = ET.parse(REPO / package / "package.xml").getroot()
    for dep in root.findall("exec_depend"):
        if dep.text.startswith("ramp_"):
            get_package_prefix(dep.text)  # raises PackageNotFoundError if not installed


@pytest.mark.parametrize("package,executable",
                         [(p, e) for p, exes in EXECUTABLES.items() for e in exes])
def test_ros2_run_finds_the_executable(package, executable):
    path = ros2_run_path(package, executable)
    assert path.is_file() and os.access(path, os.X_OK), path


@pytest.mark.parametrize("package,executable", TOOLS)
def test_tools_answer_help(package, executable):
    out = subprocess.run([str(ros2_run_path(package, executable)), "--help"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "usage" in out.stdout.lower(), out.stderr


def test_ros2_run_runs_describe():
    path = ros2_run_path("ramp_planner", "describe")
    # ros2 run appends --ros-args; the program must accept it.
    out = subprocess.run([str(path), "--robot", "hubrobo", "--json", "--ros-args"],
                         capture_output=True, text=True, timeout=120, check=True)
    described = json.loads(out.stdout)
    assert described["robot"] == "hubrobo"
    assert set(described["limbs"]) == {"lf", "lh", "rh", "rf"}


@pytest.mark.parametrize("script", ["ramp-describe", "ramp-planner", "ramp-sim-bridge",
                                    "ramp-record", "ramp-replay", "ramp-report",
                                    "ramp-run-scenario"])
def test_console_scripts_for_pip_users_exist(script):
    exe = Path(sys.prefix) / "bin" / script
    assert exe.is_file() and os.access(exe, os.X_OK), exe


def test_console_script_for_pip_users():
    exe = Path(sys.prefix) / "bin" / "ramp-describe"
    out = subprocess.run([str(exe), "--robot", "dual_arm", "--json"], capture_output=True,
                         text=True, timeout=120, check=True)
    assert set(json.loads(out.stdout)["limbs"]) == {"fixed", "swing"}


def test_describe_reports_a_bad_robot_clearly():
    out = subprocess.run([str(ros2_run_path("ramp_planner", "describe")), "--robot", "spider"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode != 0 and "spider" in out.stderr


def test_colcon_build_installs_like_ros2_expects(tmp_path):
    """colcon builds the four packages; the install space has the ament markers, the models
    and the executables where ros2 run looks."""
    colcon = shutil.which("colcon")
    assert colcon, "colcon is a test dependency (requirements.txt)"
    src = tmp_path / "src"
    shutil.copytree(REPO, src, ignore=shutil.ignore_patterns(
        ".venv", ".git", "runs", "build", "*.egg-info", "__pycache__"))
    out = subprocess.run([colcon, "build", "--base-paths", str(src), "--build-base",
                          str(tmp_path / "build"), "--install-base", str(tmp_path / "install")],
                         cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    install = tmp_path / "install"
    env = dict(os.environ, AMENT_PREFIX_PATH=os.pathsep.join(
        [str(install / p) for p in PACKAGES] + [sys.prefix]))
    check = ("from ament_index_python.packages import get_package_prefix as g;"
             "print(','.join(g(p) for p in %r))" % (PACKAGES,))
    prefixes = subprocess.run([sys.executable, "-c", check], env=env, capture_output=True,
                              text=True, check=True, timeout=120).stdout.strip().split(",")
    assert prefixes == [str(install / p) for p in PACKAGES]
    for package, exes in EXECUTABLES.items():
        for exe in exes:
            path = install / package / "lib" / package / exe
            assert path.is_file() and os.access(path, os.X_OK), path
    urdf = install / "ramp_planner" / "share" / "ramp_planner" / "urdf"
    assert {p.name for p in urdf.iterdir()} >= {"hubrobo.urdf", "dual_arm.urdf",
                                                "hubrobo.srdf", "dual_arm.srdf"}
