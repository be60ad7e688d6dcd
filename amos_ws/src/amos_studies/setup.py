from setuptools import find_packages, setup

PACKAGE = "amos_studies"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="amos-ros maintainers",
    maintainer_email="maintainers@amos-ros.org",
    description="Studies of the AMOS controller: the gait check, gait table and arena runs, the sweeps and the science studies.",
    license="Apache-2.0",
    extras_require={"test": ["pytest"]},
)
