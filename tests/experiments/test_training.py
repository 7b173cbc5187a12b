"""Training databases of §4.1.3 and the weight rewriting of layer files."""

from __future__ import annotations

import numpy as np
import pytest

from hmlv.errors import ConfigError
from hmlv.experiments.training import (
    declarations,
    layer_rules,
    set_weights,
    strip_weights,
    training_databases,
)

LAYER = """// a tiny layer
isLine(line)
isSector(sector)
isPerpendicular(line, line)
touches(line, line)
corner(line, line)

1.5 isLine(a) ^ isLine(b) ^ isPerpendicular(a, b) ^ touches(a, b) => corner(a, b)
-2e-1 corner(a, b) => isLine(a) ^ isLine(b) ^ isPerpendicular(a, b) ^ touches(a, b)
"""


@pytest.fixture
def layer(tmp_path):
    path = tmp_path / "layer1.mln"
    path.write_text(LAYER)
    return path


def test_rules_and_declarations(layer):
    rules = layer_rules(layer, ("corner",), ("isPerpendicular", "touches"))
    assert len(rules) == 1
    assert rules[0].head == ("corner", ("a", "b"))
    assert [p for p, _ in rules[0].body] == ["isLine", "isLine", "isPerpendicular", "touches"]
    assert rules[0].evidence == (2, 3)
    assert declarations(layer)["touches"] == ("line", "line")
    with pytest.raises(ConfigError, match="no 'body => Q' rule for other"):
        layer_rules(layer, ("corner", "other"), ("touches",))


def test_positives_negatives_one_to_two(layer, tmp_path):
    rules = layer_rules(layer, ("corner",), ("isPerpendicular", "touches"))
    paths = training_databases(rules, tmp_path / "train", 4, np.random.default_rng(3),
                               declarations(layer))
    assert len(paths) == 12
    texts = [p.read_text().splitlines() for p in paths]
    positives = [t for t in texts if any(line.startswith("corner(") for line in t)]
    negatives = [t for t in texts if t not in positives]
    assert len(positives) == 4 and len(negatives) == 8
    for text in positives:
        assert sum(line.startswith(("isPerpendicular(", "touches(")) for line in text) == 2
    for text in negatives:
        # exactly one routine atom is missing (just below its threshold), parts stay
        assert sum(line.startswith(("isPerpendicular(", "touches(")) for line in text) == 1
        assert sum(line.startswith("isLine(") for line in text) == 2
    # the example about lines gives the sector type a padding constant, false
    assert all("!isSector(PadSector)" in t for t in texts)
    # every example has its own constants
    constants = [line[line.index("(") + 1: line.index(",") if "," in line else -1]
                 for t in texts for line in t if line.startswith("isLine(")]
    assert len(set(constants)) == len(constants)


def test_strip_and_set_weights(layer):
    stripped = strip_weights(LAYER)
    assert "1.5" not in stripped and "-2e-1" not in stripped
    assert "isLine(a) ^ isLine(b) ^ isPerpendicular(a, b) ^ touches(a, b) => corner(a, b)" \
        in stripped.splitlines()
    hand = set_weights(LAYER, 0.7)
    rules = [line for line in hand.splitlines() if "=>" in line]
    assert [line.split()[0] for line in rules] == ["0.7", "0.7"]
    assert "// a tiny layer" in hand
