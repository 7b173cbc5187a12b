"""Data whose maximum-likelihood weights are known: independent smokers.

Each person x has two atoms, Smokes(x) and Cancer(x), and the model has the
clauses ``!Smokes(x) v Cancer(x)`` (w1), ``Cancer(x)`` (w2) and the unit clause
``Smokes(x)`` learnwts adds (w3).  People are independent, and the four states
of a person have log-weights ``w1`` (S=0, C=0), ``w1 + w2`` (0, 1), ``w3``
(1, 0) and ``w1 + w2 + w3`` (1, 1).  The database holds, out of n people,
counts of the four states proportional to the model's own probabilities, so
the empirical distribution is (up to rounding to whole people) the model's.
With three free weights and four states the model family is saturated, so the
maximum-likelihood weights are exactly the log-odds of the rounded counts:

``w2 = log(n01/n00)``, ``w1 = log(n11/n10) - w2``, ``w3 = w1 + log(n10/n00)``.
"""

from __future__ import annotations

import numpy as np

from hmlv.ground.model import (
    Clause,
    CompiledModel,
    Evidence,
    FormulaInfo,
    Literal,
    Predicate,
    PredicateEvidence,
    TypeDomain,
    Var,
)

STATES = ((0, 0), (0, 1), (1, 0), (1, 1))


def state_counts(n: int, w1: float, w2: float, w3: float = 0.0) -> dict[tuple[int, int], int]:
    """Whole-person counts of each (Smokes, Cancer) state, proportional to the model."""
    logw = np.array([w1, w1 + w2, w3, w1 + w2 + w3])
    p = np.exp(logw - logw.max())
    p /= p.sum()
    raw = p * n
    counts = np.floor(raw).astype(int)
    for i in np.argsort(-(raw - counts))[: n - counts.sum()]:
        counts[i] += 1
    return dict(zip(STATES, counts.tolist(), strict=True))


def ml_weights(counts: dict[tuple[int, int], int]) -> tuple[float, float, float]:
    """Exact maximum-likelihood (w1, w2, w3) of the counts (see the module docstring)."""
    n00, n01, n10, n11 = (counts[s] for s in STATES)
    w2 = np.log(n01 / n00)
    w1 = np.log(n11 / n10) - w2
    w3 = w1 + np.log(n10 / n00)
    return float(w1), float(w2), float(w3)


def people(counts: dict[tuple[int, int], int]) -> list[tuple[str, int, int]]:
    out = []
    for (s, c), k in counts.items():
        for _ in range(k):
            out.append((f"P{len(out) + 1}", s, c))
    return out


def mln_text() -> str:
    return ("Smokes(person)\nCancer(person)\n\nSmokes(x) => Cancer(x)\nCancer(x)\n")


def db_text(counts: dict[tuple[int, int], int]) -> str:
    lines = []
    for name, s, c in people(counts):
        lines.append(f"{'' if s else '!'}Smokes({name})")
        lines.append(f"{'' if c else '!'}Cancer({name})")
    return "\n".join(lines) + "\n"


def compiled(counts: dict[tuple[int, int], int]) -> tuple[CompiledModel, Evidence]:
    """The model and database built directly (without the language layer)."""
    ppl = people(counts)
    names = tuple(p[0] for p in ppl)
    x = Var(0)
    smokes = Literal("Smokes", True, (x,), ("person",))
    cancer = Literal("Cancer", True, (x,), ("person",))
    not_smokes = Literal("Smokes", False, (x,), ("person",))
    model = CompiledModel(
        types={"person": TypeDomain("person", names, (None,) * len(names))},
        predicates=(Predicate("Smokes", ("person",), (False,)),
                    Predicate("Cancer", ("person",), (False,))),
        clauses=(Clause((not_smokes, cancer), ("person",), 0.0, False, (0,)),
                 Clause((cancer,), ("person",), 0.0, False, (1,)),
                 Clause((smokes,), ("person",), 0.0, False, (2,))),
        formulas=(FormulaInfo("Smokes(x) => Cancer(x)", None, False, None),
                  FormulaInfo("Cancer(x)", None, False, None),
                  FormulaInfo("Smokes(a1)", None, False, None)),
        mode="learn")

    def ev(flag_index: int) -> PredicateEvidence:
        true = np.array([[i] for i, p in enumerate(ppl) if p[flag_index]], dtype=np.int64)
        false = np.array([[i] for i, p in enumerate(ppl) if not p[flag_index]], dtype=np.int64)
        return PredicateEvidence(true.reshape(-1, 1), false.reshape(-1, 1),
                                 np.zeros((0, 1), dtype=np.int64))

    return model, Evidence({"Smokes": ev(1), "Cancer": ev(2)})


def friends_model(n_groups: int, group_size: int, rng: np.random.Generator,
                  friend_prob: float = 0.6) -> tuple[CompiledModel, dict[str, np.ndarray]]:
    """Smokers with friendship inside groups (Friends is evidence), for dependency tests.

    Clauses: ``!Smokes(a1) v Cancer(a1)``, ``!Friends(a1,a2) v !Smokes(a1) v Smokes(a2)``,
    ``Smokes(a1)``, ``Cancer(a1)``.  Returns the model and the true Friends pairs.
    """
    n = n_groups * group_size
    names = tuple(f"P{i}" for i in range(n))
    a1, a2 = Var(0), Var(1)
    t1, t2 = ("person",), ("person", "person")
    smokes1 = Literal("Smokes", True, (a1,), t1)
    cancer1 = Literal("Cancer", True, (a1,), t1)
    model = CompiledModel(
        types={"person": TypeDomain("person", names, (None,) * n)},
        predicates=(Predicate("Friends", t2, (False, False)),
                    Predicate("Smokes", t1, (False,)),
                    Predicate("Cancer", t1, (False,))),
        clauses=(Clause((Literal("Smokes", False, (a1,), t1), cancer1), t1, 0.0, False, (0,)),
                 Clause((Literal("Friends", False, (a1, a2), t2),
                         Literal("Smokes", False, (a1,), t1),
                         Literal("Smokes", True, (a2,), t1)), t2, 0.0, False, (1,)),
                 Clause((smokes1,), t1, 0.0, False, (2,)),
                 Clause((cancer1,), t1, 0.0, False, (3,))),
        formulas=(FormulaInfo("Smokes(x) => Cancer(x)", None, False, None),
                  FormulaInfo("Friends(x,y) ^ Smokes(x) => Smokes(y)", None, False, None),
                  FormulaInfo("Smokes(a1)", None, False, None),
                  FormulaInfo("Cancer(a1)", None, False, None)),
        mode="learn")
    pairs = []
    for g in range(n_groups):
        members = range(g * group_size, (g + 1) * group_size)
        for i in members:
            for j in members:
                if i != j and rng.random() < friend_prob:
                    pairs.append((i, j))
    return model, {"Friends": np.array(pairs, dtype=np.int64).reshape(-1, 2)}


def evidence_of(true_tuples: dict[str, np.ndarray], arity: dict[str, int]) -> Evidence:
    """Evidence with the given true tuples per predicate (everything else false)."""
    out = {}
    for name, k in arity.items():
        true = np.asarray(true_tuples.get(name, np.zeros((0, k))), dtype=np.int64).reshape(-1, k)
        out[name] = PredicateEvidence(true, np.zeros((0, k), np.int64), np.zeros((0, k), np.int64))
    return Evidence(out)
