"""Training databases for a hierarchy's layers, as thesis §4.1.3 builds them.

Every layer file of the thesis's models pairs, for each query (shape) predicate
``Q``, a rule ``body => Q(...)`` with its converse, where ``body`` is a conjunction
of part atoms (``isLine(l1)``, ``lstruct(ls)``) and evidence atoms (the layer's
visual routines, ``isPerpendicular(l1, l2)``).  The thesis labels examples by the
routines' thresholds, taking positives and negatives 1:2 per predicate, just above
and just below each threshold.  At the level of the evidence files that means:

* a positive example: fresh constants, every body atom true, ``Q`` true;
* a negative example: fresh constants, every body atom true except one evidence atom
  (a routine just below its threshold, cycling through the body's routines), ``Q``
  false.

Each example is its own database (``learnwts -multipleDatabases``), so its domain
holds only its own constants.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hmlv.errors import ConfigError

from .report import write_text

__all__ = ["Rule", "declarations", "layer_rules", "training_databases", "strip_weights",
           "set_weights"]

_WEIGHTED = re.compile(r"^(\s*)([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)(\s+)(.*=>.*)$")
_ATOM = re.compile(r"(\w+)\(([^()]*)\)")
_DECLARATION = re.compile(r"^\s*(\w+)\(([^()]*)\)\s*$")


@dataclass(frozen=True)
class Rule:
    """A forward rule ``body => head`` of a layer file.

    Attributes
    ----------
    head : tuple
        ``(predicate, (variables...))``.
    body : tuple of tuple
        The body atoms in order.
    evidence : tuple of int
        Indices into ``body`` of the evidence (routine) atoms.
    """

    head: tuple[str, tuple[str, ...]]
    body: tuple[tuple[str, tuple[str, ...]], ...]
    evidence: tuple[int, ...]


def _atoms(text: str) -> list[tuple[str, tuple[str, ...]]]:
    return [(m.group(1), tuple(a.strip() for a in m.group(2).split(",")))
            for m in _ATOM.finditer(text)]


def layer_rules(path: Path, queries: tuple[str, ...], evidence: tuple[str, ...]) -> list[Rule]:
    """The forward rules of a layer file whose head is one of ``queries``.

    Raises
    ------
    ConfigError
        A query predicate without a forward rule, or a rule without evidence atoms.
    """
    rules = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        match = _WEIGHTED.match(line.split("//")[0].rstrip())
        if not match:
            continue
        body_text, head_text = match.group(4).split("=>", 1)
        head = _atoms(head_text)
        body = _atoms(body_text)
        if len(head) != 1 or head[0][0] not in queries:
            continue
        picks = tuple(i for i, (pred, _) in enumerate(body) if pred in evidence)
        if not picks:
            raise ConfigError(f"{path}: the rule for {head[0][0]} has no evidence atom to vary")
        rules.append(Rule(head[0], tuple(body), picks))
    missing = set(queries) - {r.head[0] for r in rules}
    if missing:
        raise ConfigError(f"{path}: no 'body => Q' rule for {', '.join(sorted(missing))}")
    return rules


def declarations(path: Path) -> dict[str, tuple[str, ...]]:
    """Predicate name -> argument types, from a layer file's declaration lines."""
    out = {}
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        match = _DECLARATION.match(line.split("//")[0])
        if match:
            out[match.group(1)] = tuple(a.strip() for a in match.group(2).split(","))
    return out


def _padding(types: dict[str, tuple[str, ...]]) -> dict[str, str]:
    """For each type, a false unary atom that gives it one constant (``!isSector(PadSector)``).

    A database must give every type a constant; an example about lines still
    needs a sector.  The padding constant has no true atom, so it is one more
    negative grounding of every rule.
    """
    pads = {}
    for pred, args in types.items():
        if len(args) == 1 and args[0] not in pads:
            pads[args[0]] = f"!{pred}(Pad{args[0].replace('_', '').capitalize()})"
    return pads


def _ground(atom, names: dict[str, str]) -> str:
    pred, args = atom
    return f"{pred}({', '.join(names[a] for a in args)})"


def training_databases(rules: list[Rule], folder: Path, n_positive: int,
                       rng: np.random.Generator,
                       types: dict[str, tuple[str, ...]] | None = None) -> list[Path]:
    """Write ``n_positive`` positives and ``2 n_positive`` negatives per rule, one ``.db`` each.

    ``types`` (predicate -> argument types, :func:`declarations`) lets every type
    without a constant in an example get a padding constant.

    Returns
    -------
    list of Path
        The database files, in writing order.
    """
    types = types or {}
    pads = _padding(types)
    paths = []
    counter = 0
    for r, rule in enumerate(rules):
        variables = sorted({v for _, args in rule.body + (rule.head,) for v in args})
        for k in range(3 * n_positive):
            positive = k < n_positive
            counter += 1
            names = {v: f"E{counter}{v.capitalize()}" for v in variables}
            dropped = None if positive else rule.evidence[int(rng.integers(len(rule.evidence)))]
            lines = [_ground(atom, names) for i, atom in enumerate(rule.body) if i != dropped]
            if positive:
                lines.append(_ground(rule.head, names))
            used = {types[p][i] for p, args in rule.body + (rule.head,) if p in types
                    for i in range(len(args))}
            lines += [atom for t, atom in pads.items() if t not in used]
            kind = "pos" if positive else "neg"
            path = folder / f"rule{r}-{kind}{k:03d}.db"
            write_text(path, "\n".join(lines) + "\n")
            paths.append(path)
    return paths


def strip_weights(text: str) -> str:
    """The layer file with every soft rule's weight removed (for learning)."""
    out = []
    for line in text.splitlines():
        match = _WEIGHTED.match(line)
        out.append(f"{match.group(1)}{match.group(4)}" if match else line)
    return "\n".join(out) + "\n"


def set_weights(text: str, weight: float) -> str:
    """The layer file with every soft rule's weight set to ``weight``."""
    out = []
    for line in text.splitlines():
        match = _WEIGHTED.match(line)
        out.append(f"{match.group(1)}{weight:g}{match.group(3)}{match.group(4)}" if match
                   else line)
    return "\n".join(out) + "\n"
