from glob import glob

from setuptools import find_packages, setup

PACKAGE = "amos_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/rviz", glob("rviz/*.rviz")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="amos-ros maintainers",
    maintainer_email="maintainers@amos-ros.org",
    description="Bringup of the AMOS node graph: the launch file that starts the four nodes with their params files, and the composed controller (the three controller nodes in one process).",
    license="Apache-2.0",
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [f"amos_controller = {PACKAGE}.controller:main"],
    },
)
