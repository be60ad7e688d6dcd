"""The pure parts of the science studies: the prediction and the generated document blocks."""

import math

import pytest
from amos_studies.science import predicted_attacks, replace_blocks, v_star

#: Speeds of the escape profile at v = 0, 0.35, 0.7, 1 (docs/model.md §4).
SPEEDS = [(0.0, 0.058), (0.35, 0.112), (0.7, 0.151), (1.0, 0.171)]


def test_v_star_is_where_the_gait_walks_as_fast_as_the_predator() -> None:
    # 0.14 m/s lies between 0.112 (v 0.35) and 0.151 (v 0.7): v* = 0.35 + 0.35 * 28/39.
    assert v_star(0.14, SPEEDS) == pytest.approx(0.35 + 0.35 * 0.028 / 0.039)
    assert v_star(0.05, SPEEDS) == 0.0
    assert v_star(0.18, SPEEDS) == math.inf  # faster than the fastest gait


def test_prediction_is_ceil_v_star_over_mu_paired_attacks_then_the_escape() -> None:
    assert predicted_attacks(0.35, 0.60) == 3  # ceil(1.71) = 2 caught, then escaping
    assert predicted_attacks(0.30, 0.60) == 3  # exactly 2 * mu = v*: two are enough
    assert predicted_attacks(1.0, 0.60) == 2  # one-trial learning
    assert predicted_attacks(0.35, math.inf) == math.inf


def test_generated_blocks_are_replaced_and_the_rest_kept() -> None:
    text = "intro\n<!-- science:a -->\nold\n<!-- /science:a -->\nmiddle\n"
    new, missing = replace_blocks(text, {"a": "| new |", "b": "x"})
    assert new == "intro\n<!-- science:a -->\n| new |\n<!-- /science:a -->\nmiddle\n"
    assert missing == ["b"]
