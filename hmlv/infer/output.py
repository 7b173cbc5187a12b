"""Alchemy's result-file format (spec e.4), and writing it safely.

Which atoms each method prints, and in which order:

* marginal methods (MC-SAT, Gibbs): query-formula lines first (``P(A) ^ Q(B) p``,
  raw frequency), then every unknown query atom in query order, smoothed as
  Alchemy does, ``(10000 p + 0.5) / 10001``;
* BP: every network atom (query and hidden), grouped by predicate in
  declaration order, network-variable order inside a predicate; then, still
  inside its predicate, every unknown query atom that is not in the network,
  with its exact value (0.5 for a free atom; 0 when its ``!`` block is settled
  by evidence).  Alchemy prints ``0`` for some of those and leaves the others
  out (U8, not copied);
* exact: every unknown query atom in query order, the exact marginal (raw);
* MAP (``-m``): the atoms true in the MAP state, query atoms first (query
  order), then hidden atoms (variable order); ``-a``: ``atom 0|1`` for every
  query atom.

Numbers use C++'s default stream format: ``%g`` with 6 significant digits.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from hmlv.errors import InputError
from hmlv.ground.network import GroundNetwork

__all__ = ["format_number", "smooth", "atom_names", "formula_text", "marginal_lines",
           "bp_lines", "map_true_lines", "map_all_lines", "write_atomically"]


def format_number(x: float) -> str:
    """``%g`` with 6 significant digits, as C++ ``ostream << double`` prints."""
    return f"{float(x):g}"


def smooth(p: np.ndarray) -> np.ndarray:
    """Alchemy's MC-SAT smoothing (U4): ``(10000 p + 0.5) / 10001``."""
    return (10000.0 * np.asarray(p, dtype=np.float64) + 0.5) / 10001.0


def atom_names(network: GroundNetwork, atom_ids: np.ndarray) -> list[str]:
    """Alchemy text of many ground atoms, vectorised per predicate."""
    ids = np.asarray(atom_ids, dtype=np.int64)
    out: list[str] = [""] * len(ids)
    if not len(ids):
        return out
    offsets = network.atoms.offsets
    preds = np.searchsorted(offsets, ids, side="right") - 1
    model = network.model
    for p in np.unique(preds).tolist():
        where = np.flatnonzero(preds == p)
        pred = model.predicates[p]
        if not pred.arg_types:
            for i in where.tolist():
                out[i] = pred.name
            continue
        cols = np.unravel_index(ids[where] - offsets[p], network.atoms.shapes[p])
        names = [np.asarray(model.types[t].constants, dtype=object)[c]
                 for t, c in zip(pred.arg_types, cols, strict=True)]
        for k, i in enumerate(where.tolist()):
            out[i] = f"{pred.name}({','.join(n[k] for n in names)})"
    return out


def formula_text(network: GroundNetwork, formula) -> str:
    """``P(A) ^ !Q(B)``: a query formula as Alchemy prints it."""
    names = atom_names(network, np.array([a for a, _ in formula], dtype=np.int64))
    return " ^ ".join(n if pos else "!" + n for n, (_, pos) in zip(names, formula, strict=True))


def marginal_lines(network: GroundNetwork, query_marginals: np.ndarray, *,
                   smoothed: bool, formula_probabilities: Iterable[float] = ()) -> list[str]:
    """Lines of a marginal method: query formulas (raw), then query atoms in query order."""
    lines = [f"{formula_text(network, f)} {format_number(p)}"
             for f, p in zip(network.query_formulas, formula_probabilities, strict=False)]
    values = smooth(query_marginals) if smoothed else np.asarray(query_marginals)
    names = atom_names(network, network.query_atoms)
    lines.extend(f"{n} {format_number(v)}" for n, v in zip(names, values, strict=True))
    return lines


def bp_lines(network: GroundNetwork, marginals: np.ndarray,
             query_marginals: np.ndarray) -> list[str]:
    """BP's lines: network atoms by predicate, then each predicate's off-network query atoms."""
    offsets = network.atoms.offsets
    var_pred = np.searchsorted(offsets, network.var_atom, side="right") - 1
    outside = network.query_var < 0
    q_atoms = network.query_atoms[outside]
    q_vals = np.asarray(query_marginals)[outside]
    q_pred = np.searchsorted(offsets, q_atoms, side="right") - 1
    var_names = atom_names(network, network.var_atom)
    q_names = atom_names(network, q_atoms)
    lines: list[str] = []
    for p in range(len(network.model.predicates)):
        for v in np.flatnonzero(var_pred == p).tolist():
            lines.append(f"{var_names[v]} {format_number(marginals[v])}")
        for i in np.flatnonzero(q_pred == p).tolist():
            lines.append(f"{q_names[i]} {format_number(q_vals[i])}")
    return lines


def map_true_lines(network: GroundNetwork, state: np.ndarray,
                   query_state: np.ndarray) -> list[str]:
    """``-m``: true query atoms (query order), then true hidden atoms (variable order)."""
    names = atom_names(network, network.query_atoms)
    lines = [n for n, s in zip(names, query_state, strict=True) if s]
    hidden = np.flatnonzero(~network.is_query & (np.asarray(state) > 0))
    lines.extend(atom_names(network, network.var_atom[hidden]))
    return lines


def map_all_lines(network: GroundNetwork, query_state: np.ndarray) -> list[str]:
    """``-a``: ``atom 0`` or ``atom 1`` for every query atom, in query order."""
    names = atom_names(network, network.query_atoms)
    return [f"{n} {int(s)}" for n, s in zip(names, query_state, strict=True)]


def write_atomically(path: str | Path, lines: Iterable[str]) -> None:
    """Write ``lines`` to ``path`` through a temporary file and a rename (never half-written)."""
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    except OSError as error:
        raise InputError(f"cannot write result file '{path}': {error.strerror}") from None
    try:
        with os.fdopen(fd, "w") as handle:
            for line in lines:
                handle.write(line)
                handle.write("\n")
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
