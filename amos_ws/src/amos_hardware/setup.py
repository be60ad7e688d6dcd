from glob import glob

from setuptools import find_packages, setup

PACKAGE = "amos_hardware"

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
    description="The real AMOS: a Dynamixel Protocol 2.0 servo-bus bridge with the simulator's topics, a wire-level bus emulator to test and dry-run it, and calibration.",
    license="Apache-2.0",
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [
            "hardware_bridge_node = amos_hardware.hardware_bridge_node:main",
            "bus_emulator = amos_hardware.bus_emulator:main",
            "calibrate = amos_hardware.calibrate:main",
        ],
    },
)
