from setuptools import find_packages, setup

PACKAGE = "amos_experiment"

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
    description="The AMOS predator-recognition learning experiment: the run (experiment.run) and its command line, the metrics, the figure and the video.",
    license="Apache-2.0",
    extras_require={"test": ["pytest"]},
)
