"""The layering of the product, checked from the source: who may import whom.

The controller (amos_preprocess, amos_learning, amos_cpg) builds on amos_common alone, the
simulator (amos_sim_bridge) on amos_common and the robot description (amos_description), which
itself builds on amos_common alone and loads no simulator: the controller imports no simulator
(no amos_sim_bridge, no pybullet), the simulator no controller, and amos_common none of them.
amos_hardware drives the real servos: it may import amos_common, and only its bus_emulator (the
emulated bus, a test and bench tool) may use the simulator, from inside a function, so that the
bridge node and the servo bus never load it.

Every import of every module is read with `ast` (also those inside functions, try blocks or
`if TYPE_CHECKING:`), so a lazy import cannot slip past.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest
from amos_testing import ROOT, UPSTREAM_PACKAGES

SRC = ROOT / "amos_ws" / "src"
#: Every package of the project (the workspace's, less the upstream ones it rebuilds, such as
#: tf2_msgs): an import of one of these names is an import of the project.
PROJECT = sorted(
    p.name
    for p in SRC.iterdir()
    if (p / "package.xml").is_file() and p.name not in UPSTREAM_PACKAGES
)
CONTROLLER = ("amos_preprocess", "amos_learning", "amos_cpg")
SIMULATOR = "amos_sim_bridge"
#: What the simulator is made of outside the project: loading either is loading the simulator.
SIMULATOR_LIBRARIES = ("pybullet", "pybullet_data", "pybullet_utils")
DESCRIPTION = "amos_description"
HARDWARE = "amos_hardware"
#: amos_hardware's modules that run against the real bus: they must not reach the simulator.
HARDWARE_ON_THE_BUS = ("hardware_bridge_node", "servo_bus")
#: The one amos_hardware module that may import the simulator, and only inside a function.
HARDWARE_EMULATOR = "bus_emulator"


@dataclass(frozen=True)
class Import:
    module: str  # the module that imports
    name: str  # the imported module's full dotted name
    line: int
    in_function: bool

    @property
    def top(self) -> str:
        return self.name.split(".")[0]

    def __str__(self) -> str:
        where = " (inside a function)" if self.in_function else ""
        return f"{self.module}:{self.line} imports {self.name}{where}"


def _module_name(package: str, path: Path) -> str:
    parts = path.relative_to(SRC / package).with_suffix("").parts
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _absolute(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    """The dotted name a `from ... import` names, relative imports resolved."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


class _Imports(ast.NodeVisitor):
    def __init__(self, module: str, is_package: bool) -> None:
        self.module, self.is_package = module, is_package
        self.found: list[Import] = []
        self._depth = 0

    def _function(self, node: ast.AST) -> None:
        self._depth += 1
        self.generic_visit(node)
        self._depth -= 1

    def visit_FunctionDef(self, node: ast.FunctionDef) -> None:
        self._function(node)

    def visit_AsyncFunctionDef(self, node: ast.AsyncFunctionDef) -> None:
        self._function(node)

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self.found.append(Import(self.module, alias.name, node.lineno, self._depth > 0))

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        name = _absolute(self.module, self.is_package, node)
        self.found.append(Import(self.module, name, node.lineno, self._depth > 0))
        # `from amos_x import y` may name a submodule y: record it too.
        for alias in node.names:
            if alias.name != "*":
                self.found.append(
                    Import(self.module, f"{name}.{alias.name}", node.lineno, self._depth > 0)
                )


def imports_of(package: str) -> dict[str, list[Import]]:
    """Module name -> every import in it, for each module of PACKAGE (not its tests)."""
    result = {}
    for path in sorted((SRC / package / package).rglob("*.py")):
        module = _module_name(package, path)
        visitor = _Imports(module, path.name == "__init__.py")
        visitor.visit(ast.parse(path.read_text(), filename=str(path)))
        result[module] = visitor.found
    assert result, f"no modules found for {package}"
    return result


def _project_imports(package: str) -> list[Import]:
    return [
        i
        for found in imports_of(package).values()
        for i in found
        if i.top in PROJECT and i.top != package
    ]


@pytest.mark.parametrize("package", [*CONTROLLER, DESCRIPTION])
def test_the_controller_and_the_description_import_only_amos_common_of_the_project(package):
    others = [str(i) for i in _project_imports(package) if i.top != "amos_common"]
    assert others == [], f"{package} may import only amos_common of the project"


def test_the_simulator_imports_only_amos_common_and_the_description_of_the_project():
    allowed = ("amos_common", DESCRIPTION)
    others = [str(i) for i in _project_imports(SIMULATOR) if i.top not in allowed]
    assert others == [], f"{SIMULATOR} may import only amos_common and {DESCRIPTION}"


def test_amos_common_imports_no_other_package_of_the_project():
    found = [str(i) for i in _project_imports("amos_common")]
    assert found == [], "amos_common is the base every package builds on: it imports none of them"


@pytest.mark.parametrize("package", [*CONTROLLER, "amos_common", DESCRIPTION])
def test_the_controller_and_the_description_import_no_simulator(package):
    simulator = (SIMULATOR, *SIMULATOR_LIBRARIES)
    found = [str(i) for m in imports_of(package).values() for i in m if i.top in simulator]
    assert found == [], f"{package} must run without the simulator"


def test_the_simulator_imports_no_controller():
    found = [str(i) for m in imports_of(SIMULATOR).values() for i in m if i.top in CONTROLLER]
    assert found == [], "the simulator must not depend on the controller"


def test_amos_hardware_imports_of_the_project_only_amos_common_and_in_bus_emulator_the_sim():
    wrong = []
    for i in _project_imports(HARDWARE):
        if i.top == "amos_common":
            continue
        if i.top == SIMULATOR and i.module == f"{HARDWARE}.{HARDWARE_EMULATOR}" and i.in_function:
            continue
        wrong.append(str(i))
    assert wrong == [], (
        "amos_hardware may import amos_common; only bus_emulator may import amos_sim_bridge, "
        "and only inside a function"
    )


def _reached(package: str, start: str) -> set[str]:
    """The modules of PACKAGE that START imports, directly or through other modules of it."""
    imports = imports_of(package)
    seen, todo = set(), [start]
    while todo:
        module = todo.pop()
        if module in seen or module not in imports:
            continue
        seen.add(module)
        todo.extend(i.name for i in imports[module] if i.top == package)
    return seen


@pytest.mark.parametrize("module", HARDWARE_ON_THE_BUS)
def test_the_hardware_bridge_and_the_servo_bus_reach_no_simulator(module):
    reached = _reached(HARDWARE, f"{HARDWARE}.{module}")
    assert f"{HARDWARE}.{module}" in reached, f"no module {HARDWARE}.{module}"
    imports = imports_of(HARDWARE)
    simulator = (SIMULATOR, *SIMULATOR_LIBRARIES)
    found = [str(i) for m in sorted(reached) for i in imports[m] if i.top in simulator]
    assert found == [], f"{HARDWARE}.{module} runs on the real bus: it must not load the simulator"
