"""Lifted belief propagation (Alchemy's ``-lifted -bp``): colour passing, then counting BP.

Ground BP (:mod:`hmlv.infer.bp`) starts every message at log-odds 0 and sends
all messages in parallel, so two variables (or two clauses) whose neighbourhoods
look alike to any depth receive the same messages at every iteration.  Colour
passing (Kersting, Ahmadi and Natarajan 2009, "Counting belief propagation";
Singla and Domingos 2008, "Lifted first-order belief propagation") finds these
classes on the ground network:

* every variable starts with one colour;
* a clause's colour is its weight and the (colour, sign) of the variable at
  each literal position, in order; a ``!`` block's colour is its size and the
  sorted colours of its members;
* a variable's new colour is its old colour and the multiset of (clause colour,
  position) and block colours of the factors it takes part in, read through a
  hash of the multiset (exact sums of random 28-bit numbers per label, one
  ``bincount`` each, mixed into one 62-bit key: no sorting of per-variable
  lists, no per-atom Python object);

until the number of variable colours stops growing.  The *lifted network* has
one supervariable per variable colour and one superfactor per factor colour
(one of its ground factors, whose literals now point at supervariables).  A
supervariable's belief sums each superfactor's message times the number of
such factors per variable (``n_factors(colour) / n_vars(colour)``), which is
exactly what ground BP sums; the iteration, the schedule (only odd iterations
computed without damping), Alchemy's belief reading and the convergence rule
are ground BP's, so the marginals are ground BP's to rounding.  The messages of
superfactors come from the numpy engine of ground BP (:mod:`hmlv.infer._bp_numpy`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import _bp_numpy
from hmlv.infer._common import independent_formula_probabilities
from hmlv.infer.result import InferenceResult

__all__ = ["Options", "LiftedNetwork", "lift", "run"]

#: seed of the random labels of the colour hash (fixed: the colours are a function of
#: the network only)
_HASH_SEED = 20090614
#: independent multiset hashes per round and bits of each label's number: two
#: variables with different neighbourhoods share the mixed 62-bit hash with a
#: probability of about 2**-62; the sums stay exact up to 2**(53 - _HASH_BITS) edges
#: per variable
_N_HASHES = 3
_HASH_BITS = 28


@dataclass(frozen=True)
class Options:
    """Settings of lifted BP: those of ground BP (:class:`hmlv.infer.bp.Options`).

    Attributes
    ----------
    max_steps, conv_thresh, conv_iterations, damping, stop_on_convergence,
    hard_weight, alchemy_beliefs :
        As in :class:`hmlv.infer.bp.Options` (Alchemy's ``-maxSteps``,
        ``-convThresh``, ``-convIterations``; hard clauses weigh 10).
    max_rounds : int
        Largest number of colour-passing rounds (0: until the colours are
        stable).  Stopping early merges variables that ground BP may tell
        apart, so only 0 guarantees ground BP's marginals.
    """

    max_steps: int = 1000
    conv_thresh: float = 1e-4
    conv_iterations: int = 20
    damping: float = 0.0
    stop_on_convergence: bool = True
    hard_weight: float | None = None
    alchemy_beliefs: bool = True
    max_rounds: int = 0


@dataclass(frozen=True)
class LiftedNetwork:
    """The compressed factor graph of :func:`lift`.

    Attributes
    ----------
    var_colour : int64[n_vars]
        Supervariable of each ground variable.
    n_supervars : int
    lit_ptr, edge_colour, edge_neg, weight :
        Superclauses in CSR form: literal ``j`` of superclause ``c`` is
        ``edge_colour[lit_ptr[c] + j]`` (a supervariable), negated when
        ``edge_neg`` is 1; ``weight`` per superclause (hard weights applied).
    block_ptr, block_colour :
        Superblocks (exactly-one) in CSR form over supervariables.
    edge_count, block_count : float64
        Ground factors of the superfactor of each lifted edge per ground
        variable of its supervariable.
    clause_count, block_size_count : int64
        Ground clauses per superclause and ground blocks per superblock.
    rounds : int
        Colour-passing rounds run.
    """

    var_colour: np.ndarray
    n_supervars: int
    lit_ptr: np.ndarray
    edge_colour: np.ndarray
    edge_neg: np.ndarray
    weight: np.ndarray
    block_ptr: np.ndarray
    block_colour: np.ndarray
    edge_count: np.ndarray
    block_count: np.ndarray
    clause_count: np.ndarray
    block_size_count: np.ndarray
    rounds: int

    @property
    def n_superclauses(self) -> int:
        """Number of superclauses."""
        return len(self.lit_ptr) - 1

    @property
    def n_superblocks(self) -> int:
        """Number of superblocks."""
        return len(self.block_ptr) - 1


def _dense_keys(key: np.ndarray) -> np.ndarray:
    """Dense ids ``0..m-1`` of non-negative int64 keys (equal keys, equal ids)."""
    if not len(key):
        return key.astype(np.int64)
    top = int(key.max()) + 1
    if top <= 4 * len(key) + 1024:
        # few distinct values possible: a table instead of a sort
        present = np.zeros(top, dtype=np.int64)
        present[key] = 1
        np.cumsum(present, out=present)
        return present[key] - 1
    return np.unique(key, return_inverse=True)[1].reshape(-1).astype(np.int64)


_KEY_LIMIT = 1 << 62


def _dense_rows(columns: list[np.ndarray]) -> np.ndarray:
    """Dense ids of the distinct rows whose columns (non-negative int64) are ``columns``.

    The columns are combined as one mixed-radix key while it fits in 62 bits and
    made dense again when it would not: one sort or table per overflow, never a
    sort of whole rows.
    """
    key = columns[0].astype(np.int64)
    span = int(key.max()) + 1 if len(key) else 1
    for column in columns[1:]:
        width = int(column.max()) + 1 if len(column) else 1
        if span * width >= _KEY_LIMIT:
            key = _dense_keys(key)
            span = int(key.max()) + 1 if len(key) else 1
            if span * width >= _KEY_LIMIT:
                column = _dense_keys(column)
                width = int(column.max()) + 1 if len(column) else 1
        key = key * width + column
        span *= width
    return _dense_keys(key)


def _odd(rng: np.random.Generator) -> np.uint64:
    """A random odd 64-bit multiplier (multiplication by it is a bijection mod 2**64)."""
    return np.uint64(int(rng.integers(0, 1 << 62)) * 2 + 1)


def _representatives(ids: np.ndarray, n_ids: int, rows: np.ndarray) -> np.ndarray:
    """One row of each id (any member serves: members of one colour are alike)."""
    rep = np.empty(n_ids, dtype=np.int64)
    rep[ids] = rows
    return rep


def _weight_ids(weight: np.ndarray, source: np.ndarray) -> np.ndarray:
    """Equal ids for equal weights, read through the first-order clause of each ground
    clause (a table, not a sort of every weight) when the source fixes the weight."""
    if not len(weight):
        return np.zeros(0, dtype=np.int64)
    by_source = _dense_keys(source.astype(np.int64))
    rep = _representatives(by_source, int(by_source.max()) + 1, np.arange(len(weight)))
    if not np.array_equal(weight[rep][by_source], weight):
        return np.unique(weight, return_inverse=True)[1].reshape(-1).astype(np.int64)
    return np.unique(weight[rep], return_inverse=True)[1].reshape(-1)[by_source]


def _groups(ptr: np.ndarray) -> list[tuple[int, np.ndarray]]:
    lengths = np.diff(ptr)
    present = np.flatnonzero(np.bincount(lengths)) if len(lengths) else []
    if len(present) == 1:
        return [(int(present[0]), np.arange(len(lengths)))]
    return [(int(k), np.flatnonzero(lengths == k)) for k in present]


def _factor_colours(ptr: np.ndarray, base: np.ndarray, colour: np.ndarray,
                    ordered: bool) -> tuple[np.ndarray, np.ndarray]:
    """Colour of every factor from its base colour and its members' colours.

    ``colour`` holds one colour per member (CSR by ``ptr``).  Factors of ``k``
    members are rows ``[base, colour(member_0), ...]`` (sorted member colours
    when ``ordered`` is False); returns (colour per factor, one factor of each
    colour).
    """
    out = np.empty(len(ptr) - 1, dtype=np.int64)
    reps = []
    n = 0
    for k, rows in _groups(ptr):
        cols = colour[ptr[rows][:, None] + np.arange(k)[None, :]].reshape(len(rows), k)
        if not ordered:
            cols = np.sort(cols, axis=1)
        ids = _dense_rows([base[rows]] + [cols[:, j] for j in range(k)])
        n_ids = int(ids.max()) + 1
        out[rows] = ids + n
        reps.append(_representatives(ids, n_ids, rows))
        n += n_ids
    return out, (np.concatenate(reps) if reps else np.zeros(0, dtype=np.int64))


def lift(network: GroundNetwork, hard_weight: float | None = None,
         max_rounds: int = 0) -> LiftedNetwork:
    """Colour passing on ``network``: the lifted network of counting BP.

    Parameters
    ----------
    network : GroundNetwork
    hard_weight : float or None
        As :attr:`Options.hard_weight` (hard clauses keep their stored 10 when None).
    max_rounds : int
        0: until the variable colours are stable.

    Returns
    -------
    LiftedNetwork
    """
    weight = network.weight.astype(np.float64)
    if hard_weight is not None:
        weight = np.where(network.hard, np.copysign(float(hard_weight), weight), weight)
    lit_ptr = network.lit_ptr.astype(np.int64)
    lits = network.lits.astype(np.int64)
    edge_var = lits >> 1
    signs = (lits & 1).astype(np.int64)
    block_ptr = network.block_ptr.astype(np.int64)
    block_var = network.block_vars.astype(np.int64)
    n_vars, n_clauses = network.n_vars, network.n_clauses
    n_blocks = len(block_ptr) - 1
    # a clause's own colour is its weight (length and signs enter through its literals)
    clause_base = _weight_ids(weight, network.clause_source)
    max_len = int(np.diff(lit_ptr).max()) if n_clauses else 1
    block_base = np.diff(block_ptr)
    # static parts of the variable refinement: each edge's variable and position
    lengths = np.diff(lit_ptr)
    edge_clause = np.repeat(np.arange(n_clauses), lengths)
    edge_pos = np.arange(len(lits)) - np.repeat(lit_ptr[:-1], lengths)
    edge_block = np.repeat(np.arange(n_blocks), np.diff(block_ptr))
    all_var = np.concatenate([edge_var, block_var])
    rng = np.random.default_rng(_HASH_SEED)
    colour = np.zeros(n_vars, dtype=np.int64)
    n_colours = 1 if n_vars else 0
    rounds = 0
    while True:
        # each clause literal's colour: (variable colour, sign) as one number
        lit_colour = colour[edge_var] * 2 + signs
        clause_colour, clause_first = _factor_colours(lit_ptr, clause_base, lit_colour,
                                                      ordered=True)
        block_colour, block_first = _factor_colours(block_ptr, block_base, colour[block_var],
                                                    ordered=False)
        if max_rounds and rounds >= max_rounds:
            break
        # the label of every edge: (clause colour, position), or its block's colour
        n_clause_labels = (int(clause_colour.max()) + 1) * max_len if n_clauses else 0
        labels = np.concatenate([clause_colour[edge_clause] * max_len + edge_pos,
                                 block_colour[edge_block] + n_clause_labels])
        n_labels = int(labels.max()) + 1 if len(labels) else 0
        # the new colour: a hash of the old colour and of the multiset of labels, the
        # latter an exact sum of a random integer below 2**_HASH_BITS per label (float64
        # sums of such integers are exact below 2**53), mixed into one 64-bit number
        key = colour.astype(np.uint64) * _odd(rng)
        for _ in range(_N_HASHES):
            table = rng.integers(0, 1 << _HASH_BITS, size=n_labels).astype(np.float64)
            h = np.bincount(all_var, weights=table[labels], minlength=n_vars)
            key ^= h.astype(np.uint64) * _odd(rng)
        new_colour = _dense_keys((key >> np.uint64(2)).astype(np.int64)) if n_vars else colour
        rounds += 1
        n_new = int(new_colour.max()) + 1 if n_vars else 0
        if n_new == n_colours:
            break
        colour, n_colours = new_colour, n_new
    return _build(colour, n_colours, lit_ptr, lits, weight, clause_colour, clause_first,
                  block_ptr, block_var, block_colour, block_first, rounds)


def _build(colour, n_colours, lit_ptr, lits, weight, clause_colour, clause_first,
           block_ptr, block_var, block_colour, block_first, rounds) -> LiftedNetwork:
    """The superfactors: one ground factor of each colour, over supervariables."""
    var_count = np.bincount(colour, minlength=n_colours).astype(np.float64)
    clause_count = np.bincount(clause_colour, minlength=len(clause_first))
    block_count = np.bincount(block_colour, minlength=len(block_first))

    def csr(ptr, first):
        lengths = ptr[first + 1] - ptr[first]
        new_ptr = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        edges = np.repeat(ptr[first] - new_ptr[:-1], lengths) + np.arange(new_ptr[-1])
        return new_ptr, edges, np.repeat(np.arange(len(first)), lengths)

    c_ptr, c_edges, c_of = csr(lit_ptr, clause_first)
    b_ptr, b_edges, b_of = csr(block_ptr, block_first)
    c_var = colour[lits[c_edges] >> 1]
    b_var = colour[block_var[b_edges]]
    return LiftedNetwork(
        var_colour=colour, n_supervars=int(n_colours), lit_ptr=c_ptr, edge_colour=c_var,
        edge_neg=(lits[c_edges] & 1).astype(np.int8), weight=weight[clause_first],
        block_ptr=b_ptr, block_colour=b_var,
        edge_count=clause_count[c_of] / var_count[c_var],
        block_count=block_count[b_of] / var_count[b_var],
        clause_count=clause_count.astype(np.int64), block_size_count=block_count.astype(np.int64),
        rounds=rounds)


def _check(options: Options) -> None:
    from hmlv.infer import bp

    bp._check(bp.Options(max_steps=options.max_steps, conv_thresh=options.conv_thresh,
                         conv_iterations=options.conv_iterations, damping=options.damping,
                         hard_weight=options.hard_weight))
    if options.max_rounds < 0:
        raise ConfigError(f"option max_rounds must be non-negative, got {options.max_rounds}")


@dataclass
class _State:
    """Messages of the lifted network, in log-odds (as ground BP's state arrays)."""

    f2n: np.ndarray
    n2f: np.ndarray
    bf2n: np.ndarray
    bn2f: np.ndarray
    msgprod: np.ndarray
    prev_belief: np.ndarray


def _sum_messages(lifted: LiftedNetwork, state: _State) -> np.ndarray:
    """Each supervariable's summed incoming messages, counted as ground BP sums them."""
    total = np.bincount(lifted.edge_colour, weights=state.f2n * lifted.edge_count,
                        minlength=lifted.n_supervars)
    if len(lifted.block_colour):
        total += np.bincount(lifted.block_colour, weights=state.bf2n * lifted.block_count,
                             minlength=lifted.n_supervars)
    return total


def _iterate(lifted: LiftedNetwork, plan, state: _State, options: Options, progress):
    """Ground BP's loop (:func:`hmlv.infer._bp_numpy.iterate`) on the lifted network."""
    damping = float(options.damping)
    paired = damping == 0.0
    total = options.max_steps
    every = max(1, total // 100)
    conv_count, converged, max_diff, done = 0, False, 0.0, 0
    new_f2n = np.empty_like(state.f2n)
    new_bf2n = np.empty_like(state.bf2n)
    fixed = False
    while done < total:
        done += 1
        if fixed or (paired and done % 2 == 0):
            # an even iteration (or any after a fixed point) repeats the last messages
            max_diff = 0.0
        else:
            _bp_numpy.clause_messages(plan, state.n2f, new_f2n)
            _bp_numpy.block_messages(plan, state.bn2f, new_bf2n)
            if not paired:
                new_f2n = (1.0 - damping) * new_f2n + damping * state.f2n
                new_bf2n = (1.0 - damping) * new_bf2n + damping * state.bf2n
                # ground BP's damped branch reads the variable messages of the previous sums
                state.n2f[:] = state.msgprod[lifted.edge_colour] - state.f2n
                state.bn2f[:] = state.msgprod[lifted.block_colour] - state.bf2n
            max_msg = max(_change(new_f2n, state.f2n), _change(new_bf2n, state.bf2n))
            state.f2n[:] = new_f2n
            state.bf2n[:] = new_bf2n
            state.msgprod[:] = _sum_messages(lifted, state)
            if paired:
                state.n2f[:] = state.msgprod[lifted.edge_colour] - state.f2n
                state.bn2f[:] = state.msgprod[lifted.block_colour] - state.bf2n
            now = _bp_numpy.alchemy_belief(state.msgprod)
            max_diff = _change(now, state.prev_belief)
            state.prev_belief[:] = now
            fixed = paired and max_msg == 0.0
        conv_count = conv_count + 1 if max_diff < options.conv_thresh else 0
        if conv_count >= options.conv_iterations:
            converged = True
            if options.stop_on_convergence:
                break
        if progress is not None and (done % every == 0 or done == total):
            progress(done, total)
    return done, converged, max_diff


def _change(new: np.ndarray, old: np.ndarray) -> float:
    return float(np.max(np.abs(new - old))) if new.size else 0.0


def run(network: GroundNetwork, queries: np.ndarray | None, options: Options | None = None,
        rng: np.random.Generator | None = None, *, progress=None) -> InferenceResult:
    """Lift ``network`` by colour passing and run counting BP on it.

    Parameters
    ----------
    network : GroundNetwork
    queries : int array or None
        Ignored: every variable's belief is computed (as by ground BP).
    options : Options, optional
    rng : numpy.random.Generator
        Unused (colour passing and BP are deterministic).
    progress : callable, optional
        ``progress(done, total)`` about every 1% of ``max_steps``.

    Returns
    -------
    InferenceResult
        Ground BP's fields (``method`` ``"lifted_bp"``), plus
        ``extra["supervariables"]``, ``extra["superfactors"]``,
        ``extra["colour_rounds"]`` and ``timings["lift"]``.
    """
    options = options or Options()
    _check(options)
    start = time.perf_counter()
    lifted = lift(network, options.hard_weight, options.max_rounds)
    t_lift = time.perf_counter() - start
    n_edges, n_bedges = len(lifted.edge_colour), len(lifted.block_colour)
    state = _State(np.zeros(n_edges), np.zeros(n_edges), np.zeros(n_bedges),
                   np.zeros(n_bedges), np.zeros(lifted.n_supervars),
                   np.full(lifted.n_supervars, 0.5))
    plan = _bp_numpy.make_plan(lifted.lit_ptr, lifted.edge_neg, lifted.weight, lifted.block_ptr,
                               lifted.edge_colour, lifted.block_colour, lifted.n_supervars)
    done, converged, max_diff = _iterate(lifted, plan, state, options, progress)
    super_marginals = _bp_numpy.beliefs(state.msgprod, bool(options.alchemy_beliefs))
    marginals = super_marginals[lifted.var_colour]
    how = "converged" if converged else "did not converge"
    n_factors = lifted.n_superclauses + lifted.n_superblocks
    return InferenceResult(
        method="lifted_bp", marginals=marginals, state=None, converged=converged, n_iter=done,
        message=(f"lifted BP ({lifted.n_supervars} supervariables, {n_factors} superfactors) "
                 f"{how} after {done} iterations (last max belief change {max_diff:.3g})"),
        timings={"lift": t_lift, "infer": time.perf_counter() - start},
        formula_probabilities=independent_formula_probabilities(network, marginals),
        extra={"supervariables": lifted.n_supervars, "superfactors": n_factors,
               "colour_rounds": lifted.rounds, "max_belief_change": float(max_diff)})
