from glob import glob

from setuptools import setup

package_name = "ramp_sim_bridge"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        # `ros2 run` looks only in <prefix>/lib/<package>; pip puts console scripts in bin/.
        ("lib/" + package_name, glob("scripts/*")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="RAMP stack developers",
    maintainer_email="ramp-stack@users.noreply.github.com",
    description="Emulated HubRobo and dual-arm air-floating robot: free-floating dynamics, compliant gripper contacts and detachment, behind the robots' ROS 2 interface.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "ramp-sim-bridge = ramp_sim_bridge.sim_bridge_node:main",
        ],
    },
)
