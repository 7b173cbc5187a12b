"""The ground network: flat arrays that every inference and learning algorithm reads.

This module is the contract between ``hmlv.ground.grounder`` (which builds a
:class:`GroundNetwork`) and ``hmlv.infer`` / ``hmlv.learn`` (which only read it).

Atoms
-----
Every ground atom of the model has a *global atom id*: predicate ``p`` owns the
block ``[offsets[p], offsets[p+1])`` and an atom's id is ``offsets[p]`` plus its
constant indices read as a mixed-radix number (last argument fastest), see
:class:`AtomIndex`.  The network's *variables* are the unknown atoms that take
part in inference, numbered ``0 .. n_vars-1``; ``var_atom[v]`` is the global id.

Clauses
-------
Ground clauses are stored in CSR form: the literals of clause ``c`` are
``lits[lit_ptr[c]:lit_ptr[c+1]]``, a literal being ``2*v + negated`` (so
``lit >> 1`` is the variable and ``lit & 1`` is 1 for a negative literal).
Evidence has been substituted: no clause contains an evidence atom, no clause is
already satisfied by evidence, and no clause is empty.  ``weight`` is the weight
of the ground clause (identical ground clauses summed), ``hard`` marks hard
clauses (their ``weight`` is Alchemy's stored 10, which BP uses),
``clause_source`` points back to ``CompiledModel.clauses``.

Blocks
------
``!`` blocks restricted to their unknown members: the variables
``block_vars[block_ptr[b]:block_ptr[b+1]]`` have exactly one true (a block with
a true evidence atom has no unknown member left and is absent).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hmlv.ground.model import CompiledModel

__all__ = ["AtomIndex", "GroundNetwork", "canonical_clauses"]


@dataclass(frozen=True)
class AtomIndex:
    """Arithmetic map between ground atoms and global atom ids.

    ``shapes[p]`` are the domain sizes of predicate ``p``'s arguments and
    ``offsets`` (int64[n_predicates + 1]) the first id of each predicate.
    """

    predicates: tuple[str, ...]
    shapes: tuple[tuple[int, ...], ...]
    offsets: np.ndarray

    def encode(self, predicate: int, args) -> int | np.ndarray:
        """Global id(s) of ``predicate`` with constant indices ``args`` (shape (..., arity))."""
        shape = self.shapes[predicate]
        args = np.asarray(args, dtype=np.int64)
        if not shape:
            return int(self.offsets[predicate]) if args.ndim <= 1 else np.full(
                args.shape[0], self.offsets[predicate], dtype=np.int64)
        flat = np.ravel_multi_index(tuple(np.moveaxis(args, -1, 0)), shape)
        return flat + self.offsets[predicate]

    def decode(self, atom_ids) -> tuple[np.ndarray, list[np.ndarray]]:
        """Return ``(predicate index per atom, list of argument-index arrays)``.

        The argument list has one int64 array of shape ``(len(atom_ids), arity)``
        per atom; for mixed predicates use :meth:`decode_one` or group first.
        """
        ids = np.asarray(atom_ids, dtype=np.int64)
        preds = np.searchsorted(self.offsets, ids, side="right") - 1
        args = []
        for atom, p in zip(ids.tolist(), preds.tolist(), strict=True):
            args.append(np.array(np.unravel_index(atom - int(self.offsets[p]), self.shapes[p]),
                                 dtype=np.int64) if self.shapes[p] else np.zeros(0, np.int64))
        return preds, args

    def decode_one(self, atom_id: int) -> tuple[int, tuple[int, ...]]:
        """``(predicate index, constant indices)`` of one global atom id."""
        p = int(np.searchsorted(self.offsets, atom_id, side="right") - 1)
        shape = self.shapes[p]
        if not shape:
            return p, ()
        return p, tuple(int(i) for i in np.unravel_index(atom_id - int(self.offsets[p]), shape))


@dataclass(frozen=True)
class GroundNetwork:
    """A ground Markov network in flat arrays (see the module docstring).

    Attributes
    ----------
    model : CompiledModel
        The first-order model it came from (names, types, clauses).
    atoms : AtomIndex
        Global atom ids.
    var_atom : int64[n_vars]
        Global atom id of each network variable.
    lit_ptr : int64[n_clauses + 1]
    lits : int32[nnz]
        ``2*var + negated``.
    weight : float64[n_clauses]
    hard : bool[n_clauses]
    clause_source : int32[n_clauses]
        Index into ``model.clauses`` of the first-order clause.
    block_ptr : int64[n_blocks + 1]
    block_vars : int32[...]
    query_atoms : int64[n_queries]
        Global ids of the query atoms, in Alchemy's output order (query order,
        repeats dropped, evidence atoms left out).
    query_var : int32[n_queries]
        Network variable of each query atom, or -1 when the atom is in no
        clause and no block of the network (a free atom, marginal 0.5).
    is_query : bool[n_vars]
        True for variables that are query atoms; the others are hidden atoms.
    query_formulas : tuple
        Ground conjunction query items (``P(A)^Q(B)``) as tuples of
        ``(global atom id, positive)``; Alchemy prints their probability.
    stats : dict
        Grounding figures (candidate groundings, seconds, ...).
    query_value : float64[n_queries] or None
        For each query atom with ``query_var == -1``, its exact marginal: 0.5
        for a free atom, 0 for an atom held false because another atom of its
        ``!`` block is true in the evidence, 1/k for a member of a block of k
        unknown atoms that no clause touches; NaN where ``query_var >= 0``.
    """

    model: CompiledModel
    atoms: AtomIndex
    var_atom: np.ndarray
    lit_ptr: np.ndarray
    lits: np.ndarray
    weight: np.ndarray
    hard: np.ndarray
    clause_source: np.ndarray
    block_ptr: np.ndarray
    block_vars: np.ndarray
    query_atoms: np.ndarray
    query_var: np.ndarray
    is_query: np.ndarray
    query_formulas: tuple = ()
    stats: dict = field(default_factory=dict)
    query_value: np.ndarray | None = None

    @property
    def n_vars(self) -> int:
        return int(self.var_atom.shape[0])

    @property
    def n_clauses(self) -> int:
        return int(self.weight.shape[0])

    @property
    def n_blocks(self) -> int:
        return int(self.block_ptr.shape[0] - 1)

    def clause_lits(self, c: int) -> np.ndarray:
        """Literals of clause ``c``."""
        return self.lits[self.lit_ptr[c]:self.lit_ptr[c + 1]]

    def occurrences(self) -> tuple[np.ndarray, np.ndarray]:
        """Transposed CSR ``(occ_ptr int64[2*n_vars+1], occ int32[nnz])``: clauses per literal.

        Clauses in which literal ``l`` occurs are ``occ[occ_ptr[l]:occ_ptr[l+1]]``.
        Computed once and cached.
        """
        cached = self.__dict__.get("_occ_cache")
        if cached is None:
            clause_of_lit = np.repeat(np.arange(self.n_clauses, dtype=np.int32),
                                      np.diff(self.lit_ptr))
            order = np.argsort(self.lits, kind="stable")
            counts = np.bincount(self.lits, minlength=2 * self.n_vars)
            occ_ptr = np.zeros(2 * self.n_vars + 1, dtype=np.int64)
            np.cumsum(counts, out=occ_ptr[1:])
            cached = (occ_ptr, clause_of_lit[order].astype(np.int32))
            object.__setattr__(self, "_occ_cache", cached)
        return cached

    @classmethod
    def from_clauses(
        cls,
        n_vars: int,
        clauses: list[list[int]],
        weights: list[float],
        hard: list[bool] | None = None,
        blocks: list[list[int]] | None = None,
    ) -> GroundNetwork:
        """Build a small network by hand (tests, examples).

        ``clauses`` use DIMACS-style signed, 1-based variables: ``[1, -2]`` is
        ``x0 v !x1``.  Variables are named ``X(V0)``, ``X(V1)``, ... and are all
        query atoms.

        Examples
        --------
        >>> net = GroundNetwork.from_clauses(2, [[1, -2], [2]], [1.5, -0.5])
        >>> net.n_vars, net.n_clauses, net.lits.tolist()
        (2, 2, [0, 3, 2])
        """
        from hmlv.ground.model import Clause, CompiledModel, Predicate, TypeDomain

        names = tuple(f"V{i}" for i in range(n_vars))
        model = CompiledModel(
            types={"var": TypeDomain("var", names, (None,) * n_vars)},
            predicates=(Predicate("X", ("var",), (False,)),),
            clauses=(Clause((), (), 0.0, False, ()),),
            formulas=(),
        )
        lits = [2 * (abs(x) - 1) + (x < 0) for c in clauses for x in c]
        lit_ptr = np.zeros(len(clauses) + 1, dtype=np.int64)
        np.cumsum([len(c) for c in clauses], out=lit_ptr[1:])
        blocks = blocks or []
        block_ptr = np.zeros(len(blocks) + 1, dtype=np.int64)
        np.cumsum([len(b) for b in blocks], out=block_ptr[1:])
        return cls(
            model=model,
            atoms=AtomIndex(("X",), ((n_vars,),), np.array([0, n_vars], dtype=np.int64)),
            var_atom=np.arange(n_vars, dtype=np.int64),
            lit_ptr=lit_ptr,
            lits=np.array(lits, dtype=np.int32),
            weight=np.array(weights, dtype=np.float64),
            hard=np.array(hard if hard is not None else [False] * len(clauses), dtype=bool),
            clause_source=np.zeros(len(clauses), dtype=np.int32),
            block_ptr=block_ptr,
            block_vars=np.array([v for b in blocks for v in b], dtype=np.int32),
            query_atoms=np.arange(n_vars, dtype=np.int64),
            query_var=np.arange(n_vars, dtype=np.int32),
            is_query=np.ones(n_vars, dtype=bool),
        )

    def atom_name(self, atom_id: int) -> str:
        """Alchemy's text of a ground atom: ``Name(C1,C2)``, or ``Name`` when 0-ary."""
        p, args = self.atoms.decode_one(int(atom_id))
        pred = self.model.predicates[p]
        if not pred.arg_types:
            return pred.name
        names = [self.model.types[t].constants[i]
                 for t, i in zip(pred.arg_types, args, strict=True)]
        return f"{pred.name}({','.join(names)})"


def canonical_clauses(network: GroundNetwork) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(lit_ptr, lits, keep)``: each clause's literals sorted (so by variable), a repeated
    literal merged, and clauses holding an atom and its negation (always satisfied)
    dropped; ``keep`` marks the network clauses left, in order."""
    nc = network.n_clauses
    lits = network.lits.astype(np.int64)
    lit_ptr = network.lit_ptr.astype(np.int64)
    keep = np.ones(nc, dtype=bool)
    if lits.size == 0:
        return lit_ptr, lits, keep
    clause_of = np.repeat(np.arange(nc, dtype=np.int64), np.diff(lit_ptr))
    order = np.lexsort((lits, clause_of))
    s_lit = lits[order]
    s_cl = clause_of[order]
    same_clause = s_cl[1:] == s_cl[:-1]
    dup = same_clause & (s_lit[1:] == s_lit[:-1])
    taut = same_clause & ((s_lit[1:] >> 1) == (s_lit[:-1] >> 1)) & ~dup
    if not dup.any() and not taut.any():
        return lit_ptr, s_lit, keep
    keep[s_cl[1:][taut]] = False
    first = np.ones(lits.size, dtype=bool)
    first[1:] = ~dup
    sel = first & keep[s_cl]
    counts = np.bincount(s_cl[sel], minlength=nc)[keep]
    new_ptr = np.zeros(int(keep.sum()) + 1, dtype=np.int64)
    np.cumsum(counts, out=new_ptr[1:])
    return new_ptr, s_lit[sel], keep
