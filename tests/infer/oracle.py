"""A deliberately simple brute-force enumerator, independent of ``hmlv.infer.exact``.

It loops over every 0/1 assignment with ``itertools.product`` and reads the
network's clauses literal by literal in plain Python.  Use only on tiny
networks (up to about 14 variables).
"""

from __future__ import annotations

import itertools
import math
import random

from hmlv.ground.network import GroundNetwork


def clauses_of(network):
    """List of ``(literals as (var, negated) pairs, weight, hard)``."""
    out = []
    for c in range(network.n_clauses):
        lits = [(int(lit) // 2, int(lit) % 2 == 1) for lit in network.clause_lits(c)]
        out.append((lits, float(network.weight[c]), bool(network.hard[c])))
    return out


def blocks_of(network):
    return [[int(v) for v in network.block_vars[network.block_ptr[b]:network.block_ptr[b + 1]]]
            for b in range(network.n_blocks)]


def brute_force(network, hard_as_weight=None):
    """Exact answers by enumerating all ``2**n`` states.

    Returns a dict with ``marginals`` (list), ``log_z``, ``map_weight`` (highest
    sum of satisfied soft weights), ``map_states`` (all states reaching it,
    as tuples), ``min_cost`` (smallest unsat_weight, see hmlv.infer.exact) and
    ``prob`` (a function giving the probability of a conjunction given as
    ``[(var, value), ...]``).
    """
    n = network.n_vars
    clauses = clauses_of(network)
    blocks = blocks_of(network)
    states = []
    scores = []
    for state in itertools.product((0, 1), repeat=n):
        if any(sum(state[v] for v in block) != 1 for block in blocks):
            continue
        score = 0.0
        allowed = True
        for lits, w, hard in clauses:
            satisfied = any((state[v] == 1) != neg for v, neg in lits)
            if hard and hard_as_weight is None:
                if not satisfied:
                    allowed = False
                    break
            elif hard:
                if satisfied:
                    score += math.copysign(hard_as_weight, w)
            elif satisfied:
                score += w
        if allowed:
            states.append(state)
            scores.append(score)
    if not states:
        return None
    top = max(scores)
    probs = [math.exp(s - top) for s in scores]
    z = sum(probs)
    marginals = [sum(p for p, st in zip(probs, states, strict=True) if st[v] == 1) / z
                 for v in range(n)]

    def prob(conjunction):
        return sum(p for p, st in zip(probs, states, strict=True)
                   if all(st[v] == val for v, val in conjunction)) / z

    soft_top = []
    for st in states:
        soft = sum(w for lits, w, hard in clauses
                   if not hard and any((st[v] == 1) != neg for v, neg in lits))
        soft_top.append(soft)
    map_states = [st for st, s in zip(states, scores, strict=True) if s >= top - 1e-9]
    return {
        "marginals": marginals,
        "log_z": top + math.log(z),
        "map_weight": top,
        "map_states": map_states,
        "min_cost": min(sum(w for lits, w, hard in clauses if w > 0 and not hard) - s
                        for s, sc in zip(soft_top, scores, strict=True) if sc >= top - 1e-9),
        "prob": prob,
    }


def random_network(seed, n_vars=6, n_clauses=8, max_len=4, p_hard=0.0, n_blocks=0,
                   block_size=3, weight_scale=2.0):
    """A random small network: clauses of 1..max_len literals, weights of both signs.

    Blocks (if any) take disjoint variables from the front.  Deterministic in ``seed``.
    """
    rnd = random.Random(seed)
    blocks = []
    next_var = 0
    for _ in range(n_blocks):
        if next_var + block_size > n_vars:
            break
        blocks.append(list(range(next_var, next_var + block_size)))
        next_var += block_size
    clauses, weights, hard = [], [], []
    for _ in range(n_clauses):
        size = rnd.randint(1, min(max_len, n_vars))
        chosen = rnd.sample(range(n_vars), size)
        clauses.append([(v + 1) * rnd.choice((1, -1)) for v in chosen])
        weights.append(round(rnd.uniform(-weight_scale, weight_scale), 3))
        hard.append(rnd.random() < p_hard)
    weights = [10.0 if h else w for w, h in zip(weights, hard, strict=True)]
    return GroundNetwork.from_clauses(n_vars, clauses, weights, hard=hard, blocks=blocks)


def random_tree(seed, n_factors=8, weight_scale=2.0, hard_every=0):
    """A factor graph that is a tree: every clause shares at most one variable with the rest."""
    rnd = random.Random(seed)
    clauses, weights, hard = [], [], []
    n_vars = 0
    for i in range(n_factors):
        new = rnd.randint(0 if n_vars else 1, 3)
        members = [rnd.randrange(n_vars)] if n_vars else []
        members += list(range(n_vars, n_vars + new))
        n_vars += new
        if not members:
            members = [rnd.randrange(n_vars)]
        clauses.append([(v + 1) * rnd.choice((1, -1)) for v in members])
        is_hard = bool(hard_every) and i % hard_every == 0
        weights.append(10.0 if is_hard else round(rnd.uniform(-weight_scale, weight_scale), 3))
        hard.append(is_hard)
    # unit clauses never close a loop
    for _ in range(3):
        clauses.append([(rnd.randrange(n_vars) + 1) * rnd.choice((1, -1))])
        weights.append(round(rnd.uniform(-weight_scale, weight_scale), 3))
        hard.append(False)
    return GroundNetwork.from_clauses(n_vars, clauses, weights, hard=hard)
