from glob import glob

from setuptools import find_packages, setup

PACKAGE = "amos_cpg"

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
    description="Modular neural locomotion control of AMOS: SO(2) CPG, phase switching and velocity regulating networks, motor neurons.",
    license="Apache-2.0",
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [
            "cpg_node = amos_cpg.cpg_node:main",
        ],
    },
)
