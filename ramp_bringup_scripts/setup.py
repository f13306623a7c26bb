from glob import glob

from setuptools import setup

package_name = "ramp_bringup_scripts"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name, package_name + ".bench"],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/scenarios", glob("scenarios/*.yaml")),
        ("share/" + package_name + "/layouts", glob("layouts/*.json")),
        ("share/" + package_name + "/sweeps", glob("sweeps/*.yaml")),
        # `ros2 run` looks only in <prefix>/lib/<package>; pip puts console scripts in bin/.
        ("lib/" + package_name, glob("scripts/*")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="RAMP stack developers",
    maintainer_email="ramp-stack@users.noreply.github.com",
    description="Scenario runner, MCAP recording, replay and reports of the RAMP stack.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "ramp-bag = ramp_bringup_scripts.bag_command:main",
            "ramp-paper = ramp_bringup_scripts.paper:main",
            "ramp-record = ramp_bringup_scripts.record:main",
            "ramp-replay = ramp_bringup_scripts.replay:main",
            "ramp-report = ramp_bringup_scripts.report:main",
            "ramp-run-scenario = ramp_bringup_scripts.run_scenario:main",
            "ramp-sweep = ramp_bringup_scripts.sweep:main",
        ],
    },
)
