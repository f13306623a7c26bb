from setuptools import setup

package_name = "ramp_msgs_py"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="RAMP stack developers",
    maintainer_email="ramp-stack@users.noreply.github.com",
    description="RAMP interfaces: topic names, QoS, enums, message conversions, MCAP schemas",
    license="Apache-2.0",
)
