"""ament_python package dd2lm: one ROS 2 package, four Python packages in layers (docs/architecture.md)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "dd2lm"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=["dd2lm", "dd2lm.*", "dd2lm_sim*", "dd2lm_control*", "dd2lm_hw*"]),
    package_data={"": ["*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/config/models", glob("config/models/*.yaml")),
        (f"share/{PACKAGE}/config/stack", glob("config/stack/*.yaml")),
        (f"share/{PACKAGE}/config/identified", glob("config/identified/*.yaml")),
        (f"share/{PACKAGE}/config/foxglove", glob("config/foxglove/*.json")),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="dd2lm developers",
    maintainer_email="dev@dd2lm.local",
    description="Bond-graph derived control stack for a direct-drive two-link manipulator",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "dd2lm = dd2lm.cli.main:main",
            "dd2lm_hw_node = dd2lm.nodes.hw_node:main",
            "dd2lm_observer_node = dd2lm.nodes.observer_node:main",
            "dd2lm_controller_node = dd2lm.nodes.controller_node:main",
            "dd2lm_trajectory_node = dd2lm.nodes.trajectory_node:main",
            "dd2lm_recorder_node = dd2lm.nodes.recorder_node:main",
            "dd2lm_composed = dd2lm.nodes.composed:main",
        ],
    },
)
