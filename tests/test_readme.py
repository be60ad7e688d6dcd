"""The README documents what users rely on: every parameter, the two commands, every package."""

from __future__ import annotations

from pathlib import Path

import pytest
from amos_cpg.cpg_node import parameter_specs as cpg_specs
from amos_learning.ico_node import PARAMETERS as ICO_PARAMETERS
from amos_preprocess.preprocess_node import parameter_specs as preprocess_specs
from amos_sim_bridge.sim_bridge_node import PARAMETERS as SIM_PARAMETERS

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


@pytest.mark.parametrize(
    ("node", "specs"),
    [
        ("preprocess_node", preprocess_specs()),
        ("ico_node", list(ICO_PARAMETERS)),
        ("cpg_node", cpg_specs()),
        ("sim_bridge_node", list(SIM_PARAMETERS)),
    ],
)
def test_readme_lists_every_parameter_of_each_node(node: str, specs) -> None:
    section = README.split(f"#### {node}")[1].split("####")[0]
    missing = [spec.name for spec in specs if f"| `{spec.name}` |" not in section]
    assert not missing, f"README parameter table of {node} lacks {missing}"


def test_readme_quick_start_has_the_two_commands() -> None:
    quick_start = README.split("## Quick start")[1].split("\n## ")[0]
    assert "./scripts/experiment.sh" in quick_start and "./scripts/test.sh" in quick_start


def test_readme_figures_exist() -> None:
    for name in ("docs/figure_default.png", "docs/figure_compare.png"):
        assert name in README
        assert (Path(__file__).resolve().parents[1] / name).stat().st_size > 10_000
