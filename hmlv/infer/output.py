"""Alchemy's result-file format (user guide §2.3), and writing it safely.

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

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from hmlv._io import write_lines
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
    """Alchemy text of many ground atoms, vectorised per predicate.

    The names are built column by column as numpy object arrays (one string
    concatenation per argument over a whole predicate), never atom by atom in
    Python code.
    """
    ids = np.asarray(atom_ids, dtype=np.int64)
    if not len(ids):
        return []
    offsets = network.atoms.offsets
    preds = np.searchsorted(offsets, ids, side="right") - 1
    model = network.model
    out = np.empty(len(ids), dtype=object)
    for p in np.flatnonzero(np.bincount(preds)).tolist():
        where = np.flatnonzero(preds == p)
        pred = model.predicates[p]
        if not pred.arg_types:
            out[where] = pred.name
            continue
        cols = np.unravel_index(ids[where] - offsets[p], network.atoms.shapes[p])
        last = len(pred.arg_types) - 1
        text = None
        for k, (t, c) in enumerate(zip(pred.arg_types, cols, strict=True)):
            constants = model.types[t].constants
            head = "" if k else pred.name + "("
            tail = ")" if k == last else ","
            if len(where) >= len(constants):
                # many atoms: each piece ("P(" + constant + ",") made once per constant
                column = np.asarray([head + name + tail for name in constants],
                                    dtype=object)[c]
            else:
                column = head + np.asarray(constants, dtype=object)[c] + tail
            text = column if text is None else text + column
        out[where] = text
    return out.tolist()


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
    if len(names) != len(values):
        raise ValueError(f"{len(names)} query atoms but {len(values)} marginals")
    lines.extend(name_value_lines(names, values))
    return lines


def bp_lines(network: GroundNetwork, marginals: np.ndarray,
             query_marginals: np.ndarray, query_names=None) -> list[str]:
    """BP's lines: network atoms by predicate, then each predicate's off-network query atoms.

    ``query_names`` may give the names of ``network.query_atoms`` already made
    (``InferenceResult.query_atoms``), so that they are not built twice.
    """
    offsets = network.atoms.offsets
    n_vars = len(network.var_atom)
    query_var = np.asarray(network.query_var)
    outside = query_var < 0
    q_atoms = network.query_atoms[outside]
    q_vals = np.asarray(query_marginals, dtype=np.float64)[outside]
    if query_names is not None and len(query_names) == len(network.query_atoms):
        q_all = np.asarray(query_names, dtype=object)
        var_names = np.empty(n_vars, dtype=object)
        named = np.zeros(n_vars, dtype=bool)
        var_names[query_var[~outside]] = q_all[~outside]
        named[query_var[~outside]] = True
        rest = np.flatnonzero(~named)
        var_names[rest] = atom_names(network, network.var_atom[rest])
        q_names = q_all[outside]
    else:
        var_names = np.asarray(atom_names(network, network.var_atom), dtype=object)
        q_names = np.asarray(atom_names(network, q_atoms), dtype=object)
    # network atoms first within each predicate (stable sort keeps variable order)
    names = np.concatenate([var_names, q_names])
    values = np.concatenate([np.asarray(marginals, dtype=np.float64), q_vals])
    pred = np.concatenate([np.searchsorted(offsets, network.var_atom, side="right"),
                           np.searchsorted(offsets, q_atoms, side="right")])
    if len(pred) < 2 or bool((pred[1:] >= pred[:-1]).all()):
        return name_value_lines(names, values)  # already grouped
    order = np.argsort(pred, kind="stable")
    return name_value_lines(names[order], values[order])


def name_value_lines(names, values) -> list[str]:
    """``name value`` lines, each distinct value formatted once (``%g``, 6 digits)."""
    names = np.asarray(names, dtype=object)
    values = np.asarray(values, dtype=np.float64)
    if not len(names):
        return []
    # np.unique holds -0.0 equal to 0.0: format those (rare) values on their own
    unique, inverse = np.unique(values + 0.0, return_inverse=True)
    # the separating space joins each value's text: one string concatenation per line
    text = np.array([" " + format(v, "g") for v in unique.tolist()] or [""], dtype=object)
    column = text[inverse.reshape(-1)]
    negative_zero = np.flatnonzero((values == 0.0) & np.signbit(values))
    column[negative_zero] = " " + format(-0.0, "g")
    return (names + column).tolist()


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
    """Write ``lines`` to ``path`` through :mod:`hmlv._io` (never half-written)."""
    write_lines(path, lines, what="result file")
