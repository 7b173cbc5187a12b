"""The ground network of the non-evidence atoms, with each ground clause's parameter.

Discriminative learning works on the network of the *variable* atoms (the
``-ne`` predicates, plus open-world predicates without evidence): every
grounding of every clause is reduced by the evidence; groundings settled by
evidence only add a constant to a count (which cancels in the gradient of the
conditional log-likelihood) and are dropped.  Each remaining ground clause
keeps its first-order clause, so the count of true groundings per parameter in
any state is one sparse product (:meth:`LearningNetwork.counts`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from hmlv.ground.network import GroundNetwork
from hmlv.learn.templates import TrainingWorld
from hmlv.learn.weights import WeightMap

__all__ = ["LearningNetwork", "build_learning_network", "valid_block_state", "variable_atoms"]


@dataclass(frozen=True)
class LearningNetwork:
    """A ground network whose clause weights are functions of the learned parameters.

    Attributes
    ----------
    network : GroundNetwork
        Variables are the non-evidence atoms; weights are those of ``w = 0``.
    param : int64[n_clauses]
        Parameter of each ground clause, or -1 for a fixed one.
    coef : float64[n_clauses]
    fixed : float64[n_clauses]
    feature_matrix : scipy.sparse.csr_matrix (n_clauses, n_weights)
        ``coef`` at ``(clause, param)``: counts per parameter = ``sat @ feature_matrix``.
    train_state : int8[n_vars]
        Training labels of the variables.
    train_counts : float64[n_weights]
        Per-parameter true counts of the network's clauses in the training state.
    total_train_counts : float64[n_weights]
        Per-parameter true counts over all groundings (evidence-settled ones too).
    min_groundings : int
        Fewest groundings of any clause (Alchemy's rule for the MC-SAT sample count).
    """

    network: GroundNetwork
    param: np.ndarray
    coef: np.ndarray
    fixed: np.ndarray
    feature_matrix: sp.csr_matrix
    train_state: np.ndarray
    train_counts: np.ndarray
    total_train_counts: np.ndarray
    min_groundings: int

    @property
    def n_weights(self) -> int:
        return int(self.feature_matrix.shape[1])

    def clause_weights(self, w: np.ndarray) -> np.ndarray:
        """Weight of every ground clause for parameters ``w``."""
        out = self.fixed.copy()
        learned = self.param >= 0
        out[learned] = self.coef[learned] * np.asarray(w, dtype=np.float64)[self.param[learned]]
        return out

    def with_weights(self, w: np.ndarray) -> GroundNetwork:
        """A copy of the network carrying the clause weights of ``w``."""
        net = self.network
        return GroundNetwork(
            model=net.model, atoms=net.atoms, var_atom=net.var_atom, lit_ptr=net.lit_ptr,
            lits=net.lits, weight=self.clause_weights(w), hard=net.hard,
            clause_source=net.clause_source, block_ptr=net.block_ptr, block_vars=net.block_vars,
            query_atoms=net.query_atoms, query_var=net.query_var, is_query=net.is_query)

    def satisfied(self, states: np.ndarray) -> np.ndarray:
        """bool[n_states, n_clauses]: which ground clauses each state satisfies."""
        states = np.atleast_2d(np.asarray(states, dtype=bool))
        net = self.network
        if net.n_clauses == 0:
            return np.zeros((states.shape[0], 0), dtype=bool)
        values = states[:, net.lits >> 1] != (net.lits & 1).astype(bool)
        return np.logical_or.reduceat(values, net.lit_ptr[:-1], axis=1)

    def counts(self, states: np.ndarray) -> np.ndarray:
        """float64[n_states, n_weights]: true counts per parameter in each state."""
        sat = self.satisfied(states).astype(np.float64)
        return np.asarray((self.feature_matrix.T @ sat.T).T)


def variable_atoms(world: TrainingWorld, non_evidence: set[str]) -> np.ndarray:
    """bool[n_atoms]: atoms of ``non_evidence`` predicates and of predicates with no lines."""
    pred = world.predicate_of_atoms()
    names = [p.name for p in world.model.predicates]
    chosen = np.array([(n in non_evidence) or (not world.has_lines[i] and not world.computed[i])
                       for i, n in enumerate(names)], dtype=bool)
    return chosen[pred] if len(pred) else np.zeros(0, dtype=bool)


def _blocks(world: TrainingWorld, is_variable: np.ndarray,
            var_of_atom: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``!`` blocks over the variables: atoms of a predicate agreeing on the unmarked arguments.

    A block with an atom that is not a variable (evidence) is left out: the
    evidence already settles it.
    """
    groups: list[np.ndarray] = []
    offsets = world.atoms.offsets
    for p, pred in enumerate(world.model.predicates):
        if not pred.has_block:
            continue
        ids = np.arange(offsets[p], offsets[p + 1], dtype=np.int64)
        if not is_variable[ids].any():
            continue
        shape = world.atoms.shapes[p]
        args = np.stack(np.unravel_index(ids - offsets[p], shape), axis=1)
        free = [i for i, u in enumerate(pred.unique) if not u]
        key = (np.ravel_multi_index(tuple(args[:, free].T), tuple(shape[i] for i in free))
               if free else np.zeros(len(ids), dtype=np.int64))
        order = np.argsort(key, kind="stable")
        cuts = np.flatnonzero(np.diff(key[order])) + 1
        for members in np.split(ids[order], cuts):
            if is_variable[members].all() and len(members) > 1:
                groups.append(var_of_atom[members])
    block_ptr = np.zeros(len(groups) + 1, dtype=np.int64)
    np.cumsum([len(g) for g in groups], out=block_ptr[1:])
    block_vars = (np.concatenate(groups) if groups else np.zeros(0)).astype(np.int32)
    return block_ptr, block_vars


def valid_block_state(state: np.ndarray, block_ptr: np.ndarray, block_vars: np.ndarray,
                      rng: np.random.Generator | None = None) -> np.ndarray:
    """A copy of ``state`` with exactly one true member per block (first true, else random)."""
    out = np.array(state, dtype=np.int8, copy=True)
    for b in range(len(block_ptr) - 1):
        members = block_vars[block_ptr[b]:block_ptr[b + 1]]
        true = members[out[members] == 1]
        keep = true[0] if len(true) else (
            members[rng.integers(len(members))] if rng is not None else members[0])
        out[members] = 0
        out[keep] = 1
    return out


def build_learning_network(world: TrainingWorld, wmap: WeightMap,
                           is_variable: np.ndarray) -> LearningNetwork:
    """Reduce every grounding by the evidence and keep those over variable atoms.

    Parameters
    ----------
    world : TrainingWorld
    wmap : WeightMap
    is_variable : bool[n_atoms]
        Atoms that are network variables (see :func:`variable_atoms`).
    """
    var_atom = np.flatnonzero(is_variable).astype(np.int64)
    var_of_atom = np.full(world.n_atoms, -1, dtype=np.int64)
    var_of_atom[var_atom] = np.arange(len(var_atom), dtype=np.int64)
    block_ptr, block_vars = _blocks(world, is_variable, var_of_atom)
    lit_chunks, len_chunks, src_chunks = [], [], []
    for g in world.groundings:
        c = g.clause
        if wmap.index[c] < 0 and not wmap.hard[c] and wmap.fixed[c] == 0.0:
            continue
        ids = g.atoms
        if ids.shape[0] == 0 or ids.shape[1] == 0:
            continue
        is_var = is_variable[ids]
        fixed_true = ~is_var & (world.truth[ids] != g.negated)
        keep = is_var.any(axis=1) & ~fixed_true.any(axis=1)
        if not keep.any():
            continue
        ids, is_var = ids[keep], is_var[keep]
        neg = np.broadcast_to(g.negated, ids.shape)
        lit_chunks.append((2 * var_of_atom[ids[is_var]] + neg[is_var]).astype(np.int32))
        len_chunks.append(is_var.sum(axis=1))
        src_chunks.append(np.full(ids.shape[0], c, dtype=np.int32))
    if lit_chunks:
        lits = np.concatenate(lit_chunks)
        lengths = np.concatenate(len_chunks)
        source = np.concatenate(src_chunks)
    else:
        lits, lengths, source = (np.zeros(0, np.int32), np.zeros(0, np.int64),
                                 np.zeros(0, np.int32))
    lit_ptr = np.zeros(len(lengths) + 1, dtype=np.int64)
    np.cumsum(lengths, out=lit_ptr[1:])
    param = wmap.index[source]
    coef = np.where(param >= 0, wmap.coef[source], 0.0)
    fixed = np.where(param >= 0, 0.0, wmap.fixed[source])
    hard = wmap.hard[source]
    learned = np.flatnonzero(param >= 0)
    features = sp.csr_matrix((coef[learned], (learned, param[learned])),
                             shape=(len(source), wmap.n_weights))
    n_vars = len(var_atom)
    network = GroundNetwork(
        model=world.model, atoms=world.atoms, var_atom=var_atom, lit_ptr=lit_ptr, lits=lits,
        weight=fixed.copy(), hard=hard.astype(bool), clause_source=source,
        block_ptr=block_ptr, block_vars=block_vars,
        query_atoms=var_atom.copy(), query_var=np.arange(n_vars, dtype=np.int32),
        is_query=np.ones(n_vars, dtype=bool))
    train_state = world.truth[var_atom].astype(np.int8)
    lnet = LearningNetwork(network, param, coef, fixed, features, train_state,
                           np.zeros(wmap.n_weights), wmap.features(world.clause_true_counts()),
                           min((g.n_groundings for g in world.groundings), default=1))
    train = lnet.counts(train_state[None, :])[0] if n_vars else np.zeros(wmap.n_weights)
    object.__setattr__(lnet, "train_counts", train)
    return lnet
