from glob import glob

from setuptools import find_packages, setup

PACKAGE = "amos_recorder"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="amos-ros maintainers",
    maintainer_email="maintainers@amos-ros.org",
    description="The AMOS recorder: every topic of the graph to a rosbag2 bag and one row per tick to timeseries.csv.",
    license="Apache-2.0",
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [
            "recorder_node = amos_recorder.recorder_node:main",
        ],
    },
)
