"""Grounding: a compiled model plus evidence becomes a :class:`GroundNetwork` of flat arrays.

Steps (each vectorised over all groundings of a clause):

1. World rules and evidence (:mod:`hmlv.ground.worlds`): closed / open world,
   query predicates open, ``!`` blocks with a true evidence atom hold the
   others false.
2. Each first-order clause is grounded by joins
   (:mod:`hmlv.ground.clause_grounding`); groundings satisfied by evidence are
   dropped and evidence-false literals removed; weight-0 soft clauses are skipped.
3. Inside each ground clause repeated literals are merged and tautologies
   (``A v !A``) dropped; a soft unit clause with a negative literal becomes the
   positive literal with the weight negated (Alchemy ``mrf.h``); identical ground
   clauses are merged, their weights summed (a merged clause is hard if any part is).
4. Query-relevant pruning (:mod:`hmlv.ground.prune`), then variables are
   numbered in order of first appearance in the clause sequence, followed by
   block members that appear in no clause.

Negative weights are kept as they are: the algorithms handle them.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence

import numpy as np

from hmlv.errors import UnknownConstantError, UnknownPredicateError, did_you_mean
from hmlv.ground.clause_grounding import ground_clause, ground_unit_code, is_ground_unit
from hmlv.ground.memory import MemoryGuard
from hmlv.ground.model import CompiledModel, Evidence
from hmlv.ground.network import GroundNetwork
from hmlv.ground.prune import relevant_components
from hmlv.ground.query_items import QueryItem, resolve_items
from hmlv.ground.worlds import BLOCKED, TRUE, UNKNOWN, World, build_atom_index, build_world

__all__ = ["ground", "SoftEvidence"]

#: a soft-evidence item: (predicate name, constant names or indices, weight)
SoftEvidence = tuple[str, Sequence, float]


def _soft_units(model: CompiledModel, world: World, soft_evidence: Iterable[SoftEvidence]
                ) -> tuple[np.ndarray, np.ndarray]:
    """Global ids and weights of soft-evidence atoms; those atoms are made unknown."""
    ids, weights = [], []
    names = [p.name for p in model.predicates]
    for name, args, weight in soft_evidence:
        try:
            p = model.predicate_index(name)
        except KeyError:
            raise UnknownPredicateError(f"unknown predicate '{name}' in soft evidence"
                                        f"{did_you_mean(name, names)}") from None
        pred = model.predicates[p]
        idx = []
        for a, t in zip(args, pred.arg_types, strict=True):
            if isinstance(a, (int, np.integer)):
                idx.append(int(a))
            else:
                try:
                    idx.append(model.types[t].index(a))
                except KeyError:
                    raise UnknownConstantError(
                        f"unknown constant '{a}' of type '{t}' in soft evidence"
                        f"{did_you_mean(a, model.types[t].constants)}") from None
        local = int(np.ravel_multi_index(tuple(idx), world.atoms.shapes[p])) if idx else 0
        truth = world.by_name[name]
        if truth.dense is not None:
            truth.dense[local] = UNKNOWN
        else:
            truth.true_ids = truth.true_ids[truth.true_ids != local]
            truth.false_ids = truth.false_ids[truth.false_ids != local]
            truth.unknown_ids = np.union1d(truth.unknown_ids, [local]).astype(np.int64)
        ids.append(local + int(world.atoms.offsets[p]))
        weights.append(float(weight))
    return np.array(ids, dtype=np.int64), np.array(weights, dtype=np.float64)


def _clean_rows(codes: np.ndarray) -> np.ndarray:
    """Merge repeated literals inside each row; drop rows that are tautologies."""
    if codes.shape[1] < 2 or len(codes) == 0:
        return codes
    big = np.iinfo(np.int64).max
    s = np.sort(np.where(codes < 0, big, codes), axis=1)
    valid = (s[:, 1:] != big) & (s[:, :-1] != big)
    dup = valid & (s[:, 1:] == s[:, :-1])
    taut = valid & ~dup & ((s[:, 1:] >> 1) == (s[:, :-1] >> 1))
    bad = taut.any(axis=1)
    has_dup = dup.any(axis=1)
    if has_dup.any():
        fixed = s[has_dup].copy()
        d = dup[has_dup]
        fixed[:, 1:][d] = -1
        fixed[fixed == big] = -1
        codes = codes.copy()
        codes[has_dup] = fixed
    return codes[~bad]


#: atom-id ranges up to this size use dense scratch arrays instead of sorting ...
_DENSE_IDS = 1 << 26


def _dense_ok(bound: int, n: int) -> bool:
    """... when the range is also small next to the data (scratch memory stays O(data))."""
    return bound <= _DENSE_IDS and bound <= max(1 << 20, 8 * n)


def _first_index(keys: np.ndarray, bound: int) -> np.ndarray:
    """For every element, the index of the first element with the same key."""
    n = len(keys)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    idx = np.arange(n, dtype=np.int64)
    if _dense_ok(bound, n):
        first = np.empty(bound, dtype=np.int64)
        first[keys[::-1]] = idx[::-1]  # the last write wins: the smallest index
        return first[keys]
    order = np.argsort(keys, kind="stable")
    sk = keys[order]
    start = np.ones(n, dtype=bool)
    start[1:] = sk[1:] != sk[:-1]
    group_first = order[np.flatnonzero(start)]
    rep = np.empty(n, dtype=np.int64)
    rep[order] = group_first[np.cumsum(start) - 1]
    return rep


def _first_rows(mat: np.ndarray) -> np.ndarray:
    """For every row, the index of the first identical row (stable lexsort)."""
    n = len(mat)
    order = np.lexsort(mat.T[::-1])
    sm = mat[order]
    start = np.ones(n, dtype=bool)
    start[1:] = (sm[1:] != sm[:-1]).any(axis=1)
    group_first = order[np.flatnonzero(start)]
    rep = np.empty(n, dtype=np.int64)
    rep[order] = group_first[np.cumsum(start) - 1]
    return rep


def _merge_identical(lit_ptr: np.ndarray, codes: np.ndarray, code_bound: int) -> np.ndarray:
    """Representative (first identical clause) of every ground clause."""
    n = len(lit_ptr) - 1
    rep = np.arange(n, dtype=np.int64)
    lengths = np.diff(lit_ptr)
    for length in np.unique(lengths).tolist():
        members = np.flatnonzero(lengths == length)
        if len(members) < 2:
            continue
        starts = lit_ptr[members]
        if length == 1:
            rep[members] = members[_first_index(codes[starts], code_bound)]
            continue
        mat = np.sort(codes[starts[:, None] + np.arange(length)[None, :]], axis=1)
        rep[members] = members[_first_rows(mat)]
    return rep


def _unique_in_order(seq: np.ndarray, bound: int) -> np.ndarray:
    """Distinct values of ``seq`` in order of first appearance."""
    if len(seq) == 0:
        return seq.astype(np.int64)
    first = _first_index(seq, bound)
    return seq[np.flatnonzero(first == np.arange(len(seq)))]


def _positions(keys: np.ndarray, values: np.ndarray, bound: int) -> np.ndarray:
    """Index of each of ``values`` in the distinct array ``keys`` (-1 when absent)."""
    if _dense_ok(bound, len(keys) + len(values)):
        table = np.full(bound, -1, dtype=np.int64)
        table[keys] = np.arange(len(keys), dtype=np.int64)
        return table[values]
    order = np.argsort(keys)
    sk = keys[order]
    pos = np.minimum(np.searchsorted(sk, values), max(len(sk) - 1, 0))
    found = (sk[pos] == values) if len(sk) else np.zeros(len(values), dtype=bool)
    return np.where(found, order[pos] if len(sk) else -1, -1)


def _number_in_order(seq: np.ndarray, more: np.ndarray, bound: int
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Distinct values of ``seq`` in order of first appearance, and the position in
    them of every element of ``seq`` followed by every element of ``more`` (-1: absent)."""
    n = len(seq)
    if not _dense_ok(bound, n + len(more)) or n >= np.iinfo(np.int32).max:
        distinct = _unique_in_order(seq, bound)
        return distinct, _positions(distinct, np.concatenate([seq, more]), bound)
    idx = np.arange(n, dtype=np.int32)
    table = np.empty(bound, dtype=np.int32)
    table[seq[::-1]] = idx[::-1]  # the last write wins: each value's first position
    distinct = seq[table[seq] == idx]
    table.fill(-1)
    table[distinct] = np.arange(len(distinct), dtype=np.int32)
    out = np.empty(n + len(more), dtype=np.int64)
    out[:n] = table[seq]
    out[n:] = table[more]
    return distinct, out


def _row_counts(mask: np.ndarray) -> np.ndarray:
    """``mask.sum(axis=1)`` as int64, one column at a time (faster for few columns)."""
    if mask.shape[1] > 8:
        return mask.sum(axis=1)
    out = mask[:, 0].astype(np.int64) if mask.shape[1] else np.zeros(len(mask), np.int64)
    for j in range(1, mask.shape[1]):
        out += mask[:, j]
    return out


def _sorted_unique(values: np.ndarray, bound: int) -> np.ndarray:
    if len(values) == 0:
        return values.astype(np.int64)
    if _dense_ok(bound, len(values)):
        mark = np.zeros(bound, dtype=bool)
        mark[values] = True
        return np.flatnonzero(mark).astype(np.int64)
    # a sort and a neighbour test: np.unique hashes int64 keys, several times slower here
    ordered = np.sort(values).astype(np.int64, copy=False)
    keep = np.ones(len(ordered), dtype=bool)
    keep[1:] = ordered[1:] != ordered[:-1]
    return ordered[keep]


def ground(model: CompiledModel, evidence: Evidence, *,
           queries: Sequence[QueryItem] = (),
           closed_world: Iterable[str] = (), open_world: Iterable[str] = (),
           prune: bool = True, mem_limit_kb: int | None = None,
           query_evidence: bool = False,
           soft_evidence: Iterable[SoftEvidence] = (), merge: bool = True) -> GroundNetwork:
    """Ground ``model`` with ``evidence`` into a :class:`GroundNetwork`.

    Parameters
    ----------
    model : CompiledModel
        The first-order model (``hmlv.ground.compile.compile_model``).
    evidence : Evidence
        Evidence per predicate.
    queries : sequence of QueryItem
        Alchemy's ``-q`` items (see :mod:`hmlv.infer.queries` for the text form);
        their predicates are open world.
    closed_world, open_world : iterable of str
        Predicate names of ``-cw`` / ``-ow``.
    prune : bool
        Keep only the part connected to the query atoms (default True).
    mem_limit_kb : int, optional
        Memory limit in KB (default 4 GiB).
    query_evidence : bool
        Alchemy's ``-queryEvidence``: the listed atoms of query predicates are
        the queries, every unlisted one is false evidence.
    soft_evidence : iterable of (predicate, args, weight)
        Weighted ground atoms added as unit clauses (the atoms become unknown);
        their ``clause_source`` is -1.
    merge : bool
        Merge repeated literals inside a ground clause, drop tautologies and
        merge identical ground clauses, summing their weights (Alchemy's MRF,
        used by MC-SAT and MaxWalkSAT).  ``False`` keeps one clause per
        grounding with every literal occurrence, as Alchemy's BP factor graph
        does (a repeated atom is then two edges of the factor); on a loopy
        graph BP's answer depends on it.

    Returns
    -------
    GroundNetwork

    Raises
    ------
    MemoryLimitError
        When a clause's grounding would exceed the memory limit.
    ConfigError, UnknownPredicateError, UnknownConstantError, ArityError
        For bad ``-cw``/``-q`` names.
    """
    t0 = time.perf_counter()
    atoms = build_atom_index(model)
    candidates, formulas, query_preds = resolve_items(model, atoms, list(queries))
    world = build_world(model, evidence, query_predicates=query_preds,
                        closed_world=closed_world, open_world=open_world,
                        query_evidence=query_evidence)
    soft_ids, soft_w = _soft_units(model, world, soft_evidence)
    guard = MemoryGuard(mem_limit_kb)

    code_chunks: list[np.ndarray] = []
    len_chunks: list[np.ndarray] = []
    weight_chunks: list[np.ndarray] = []
    hard_chunks: list[np.ndarray] = []
    source_chunks: list[np.ndarray] = []
    n_candidates = 0
    hard_violated = 0
    # ground unit clauses (soft evidence) are grounded without arrays; their rows
    # wait here and go in as one chunk, in clause order, before the next chunk
    units: tuple[list[int], list[float], list[bool], list[int]] = ([], [], [], [])

    def flush_units() -> None:
        if units[0]:
            code_chunks.append(np.array(units[0], dtype=np.int64))
            len_chunks.append(np.ones(len(units[0]), dtype=np.int64))
            weight_chunks.append(np.array(units[1], dtype=np.float64))
            hard_chunks.append(np.array(units[2], dtype=bool))
            source_chunks.append(np.array(units[3], dtype=np.int32))
            for part in units:
                part.clear()

    for ci, clause in enumerate(model.clauses):
        if not clause.literals or (clause.weight == 0 and not clause.hard):
            continue
        if is_ground_unit(clause):
            code = ground_unit_code(model, world, clause)
            if code is None:
                continue
            n_candidates += 1
            if code < 0:
                hard_violated += int(clause.hard)
                continue
            weight = float(clause.weight)
            if not clause.hard and code & 1:
                # soft negative unit clause -> positive literal, negated weight
                code -= 1
                weight = -weight
            guard.keep(1)
            units[0].append(code)
            units[1].append(weight)
            units[2].append(bool(clause.hard))
            units[3].append(ci)
            continue
        flush_units()
        info = model.formulas[clause.formulas[0]] if clause.formulas else None
        text = info.text if info is not None else str(ci)
        span = info.span if info is not None else None
        g = ground_clause(model, world, clause, guard, text, span)
        n_candidates += g.candidates
        if clause.hard:
            hard_violated += g.violated
        codes = _clean_rows(g.codes) if merge else g.codes
        if len(codes) == 0:
            continue
        mask = codes >= 0
        lengths = _row_counts(mask)
        keep = lengths > 0
        if not keep.all():
            codes, mask, lengths = codes[keep], mask[keep], lengths[keep]
        flat = codes.ravel() if mask.all() else codes[mask]
        guard.keep(len(flat))
        weights = np.full(len(codes), clause.weight, dtype=np.float64)
        if not clause.hard:
            # soft negative unit clause -> positive literal, negated weight
            unit_neg = (lengths == 1)
            starts = np.cumsum(lengths) - lengths
            unit_pos = starts[unit_neg]
            neg = (flat[unit_pos] & 1) == 1
            flat[unit_pos[neg]] -= 1
            w_idx = np.flatnonzero(unit_neg)[neg]
            weights[w_idx] = -weights[w_idx]
        code_chunks.append(flat)
        len_chunks.append(lengths)
        weight_chunks.append(weights)
        hard_chunks.append(np.full(len(codes), clause.hard, dtype=bool))
        source_chunks.append(np.full(len(codes), ci, dtype=np.int32))
    flush_units()
    if len(soft_ids):
        code_chunks.append(2 * soft_ids)
        len_chunks.append(np.ones(len(soft_ids), dtype=np.int64))
        weight_chunks.append(soft_w)
        hard_chunks.append(np.zeros(len(soft_ids), dtype=bool))
        source_chunks.append(np.full(len(soft_ids), -1, dtype=np.int32))

    if code_chunks:
        codes = np.concatenate(code_chunks).astype(np.int64, copy=False)
        lengths = np.concatenate(len_chunks).astype(np.int64, copy=False)
        weights = np.concatenate(weight_chunks)
        hard = np.concatenate(hard_chunks)
        source = np.concatenate(source_chunks)
    else:
        codes = np.zeros(0, np.int64)
        lengths = np.zeros(0, np.int64)
        weights = np.zeros(0, np.float64)
        hard = np.zeros(0, bool)
        source = np.zeros(0, np.int32)
    lit_ptr = np.zeros(len(lengths) + 1, dtype=np.int64)
    np.cumsum(lengths, out=lit_ptr[1:])

    # merge identical ground clauses
    n_raw = len(lengths)
    n_atoms = int(atoms.offsets[-1])
    if not merge:
        keep = hard | (weights != 0)
        if not keep.all():
            weights, hard, source = weights[keep], hard[keep], source[keep]
            codes = codes[np.repeat(keep, lengths)]
            lengths = lengths[keep]
            lit_ptr = np.zeros(len(lengths) + 1, dtype=np.int64)
            np.cumsum(lengths, out=lit_ptr[1:])
    elif n_raw:
        rep = _merge_identical(lit_ptr, codes, 2 * n_atoms)
        summed = np.bincount(rep, weights=weights, minlength=n_raw)
        any_hard = np.bincount(rep, weights=hard.astype(np.float64), minlength=n_raw) > 0
        keep = (rep == np.arange(n_raw)) & (any_hard | (summed != 0))
        weights = summed[keep]
        hard = any_hard[keep]
        source = source[keep]
        lit_keep = np.repeat(keep, lengths)
        codes = codes[lit_keep]
        lengths = lengths[keep]
        lit_ptr = np.zeros(len(lengths) + 1, dtype=np.int64)
        np.cumsum(lengths, out=lit_ptr[1:])

    # blocks with unknown members (no true evidence atom)
    block_lists: list[np.ndarray] = []
    for p, members in world.block_members.items():
        state = world.by_name[model.predicates[p].name].dense[members]
        open_blocks = ~(state == TRUE).any(axis=1) & (state == UNKNOWN).any(axis=1)
        for row in np.flatnonzero(open_blocks):
            local = members[row][state[row] == UNKNOWN]
            block_lists.append(local + int(atoms.offsets[p]))

    # query atoms: not evidence (BLOCKED atoms are held false by a block, not evidence)
    q_state = _global_states(world, candidates)
    open_query = (q_state == UNKNOWN) | (q_state == BLOCKED)
    query_atoms = candidates[open_query]
    q_state = q_state[open_query]

    clause_atoms = codes >> 1
    uniq_clause_atoms = _sorted_unique(clause_atoms, n_atoms)
    active = [b for b in block_lists
              if np.isin(b, uniq_clause_atoms, assume_unique=True).any()]
    block_cat = np.concatenate(active) if active else np.zeros(0, np.int64)
    node_atoms = _sorted_unique(np.concatenate([uniq_clause_atoms, block_cat]), n_atoms) \
        if active else uniq_clause_atoms

    # pruning
    n_clauses = len(lengths)
    clause_keep = np.ones(n_clauses, dtype=bool)
    block_keep = np.ones(len(active), dtype=bool)
    if prune and len(node_atoms):
        bptr = np.zeros(len(active) + 1, dtype=np.int64)
        np.cumsum([len(b) for b in active], out=bptr[1:])
        node_of = _positions(node_atoms, np.concatenate([clause_atoms, block_cat, query_atoms]),
                             n_atoms)
        lit_nodes = node_of[:len(clause_atoms)]
        blk_nodes = node_of[len(clause_atoms):len(clause_atoms) + len(block_cat)]
        qn = node_of[len(clause_atoms) + len(block_cat):]
        relevant = relevant_components(len(node_atoms), lit_ptr, lit_nodes, bptr, blk_nodes,
                                       qn[qn >= 0])
        if n_clauses:
            clause_keep = relevant[lit_nodes[lit_ptr[:-1]]]
        if active:
            block_keep = relevant[blk_nodes[bptr[:-1]]]
    elif prune:
        clause_keep[:] = False
    if not clause_keep.all():
        lit_keep = np.repeat(clause_keep, lengths)
        codes = codes[lit_keep]
        clause_atoms = clause_atoms[lit_keep]
        lengths = lengths[clause_keep]
        weights = weights[clause_keep]
        hard = hard[clause_keep]
        source = source[clause_keep]
        lit_ptr = np.zeros(len(lengths) + 1, dtype=np.int64)
        np.cumsum(lengths, out=lit_ptr[1:])
    active = [b for b, k in zip(active, block_keep, strict=True) if k]

    # variables: first appearance in the clause sequence, then block-only members
    seq = np.concatenate([clause_atoms] + active) if active else clause_atoms
    block_cat = np.concatenate(active) if active else np.zeros(0, np.int64)
    var_atom, var_of = _number_in_order(seq, query_atoms, n_atoms)
    lits = var_of[:len(clause_atoms)].astype(np.int32)
    lits *= 2
    lits += (codes & 1).astype(np.int32)
    block_ptr = np.zeros(len(active) + 1, dtype=np.int64)
    np.cumsum([len(b) for b in active], out=block_ptr[1:])
    block_vars = var_of[len(clause_atoms):len(clause_atoms) + len(block_cat)].astype(np.int32)

    # query variables and the exact values of query atoms outside the network
    query_var = var_of[len(clause_atoms) + len(block_cat):].astype(np.int32)
    in_net = query_var >= 0
    query_value = np.full(len(query_atoms), np.nan)
    out = ~in_net
    query_value[out] = 0.5
    query_value[out & (q_state == BLOCKED)] = 0.0
    for b in block_lists:
        if len(b) and not np.isin(b, node_atoms, assume_unique=True).any():
            hit = out & np.isin(query_atoms, b)
            query_value[hit] = 1.0 / len(b)
    is_query = np.zeros(len(var_atom), dtype=bool)
    is_query[query_var[in_net]] = True

    stats = {
        "candidate_groundings": int(n_candidates),
        "ground_clauses_before_merge": int(n_raw),
        "hard_clauses_violated_by_evidence": int(hard_violated),
        "seconds": time.perf_counter() - t0,
        # the memory guard's prediction of the run's peak, and its parts
        "memory_estimate": int(guard.estimate),
        "memory_resident": int(guard.resident),
        "memory_literals": int(guard.literals),
        "memory_largest_step": int(guard.largest_step),
    }
    return GroundNetwork(
        model=model, atoms=atoms, var_atom=var_atom.astype(np.int64, copy=False),
        lit_ptr=lit_ptr, lits=lits, weight=weights.astype(np.float64), hard=hard.astype(bool),
        clause_source=source.astype(np.int32), block_ptr=block_ptr,
        block_vars=block_vars.astype(np.int32),
        query_atoms=query_atoms.astype(np.int64, copy=False),
        query_var=query_var, is_query=is_query, query_formulas=tuple(formulas),
        stats=stats, query_value=query_value)


def _global_states(world: World, gids: np.ndarray) -> np.ndarray:
    """State codes of atoms given by global id."""
    out = np.zeros(len(gids), dtype=np.int8)
    if not len(gids):
        return out
    offsets = world.atoms.offsets
    preds = np.searchsorted(offsets, gids, side="right") - 1
    if len(preds) and preds[0] == preds[-1] and (preds == preds[0]).all():
        truth = world.by_name[world.atoms.predicates[int(preds[0])]]
        return truth.values(gids - offsets[int(preds[0])]).astype(np.int8, copy=False)
    for p in np.flatnonzero(np.bincount(preds)):
        sel = preds == p
        truth = world.by_name[world.atoms.predicates[p]]
        out[sel] = truth.values(gids[sel] - offsets[p])
    return out
