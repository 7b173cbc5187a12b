"""Exact conditional log-likelihood of the univ example (``a1-univ.mln``), lifted.

An independent reference for ``test_univ.py``: the penalised CLL that both
Alchemy's ``-d`` and hmlv's optimise, computed exactly on the 255 query atoms
of ``a1-univ-train.db`` (no sampling), so learned weights can be scored on the
objective itself and not only on the 24-atom test set.

How: given every ``student``/``professor`` value, the ``advisedBy(s,p)`` atoms
are independent (each occurs only in clauses with ``student(s)`` and
``professor(p)``), so they are summed out in closed form: a factor
``g_sp(student(s), professor(p))`` per ordered pair.  Pairs that share no
publication have a factor that depends only on the evidence classes of ``s``
and ``p`` (phase, position), so their total depends only on how many persons
of each class are students and professors; pairs that share publications
join their persons into small components that are enumerated.  ``log Z`` is
a sum over the per-class counts, accumulated component by component.

The clause order is the model's (Alchemy's ``learnwts`` order, 23 clauses):
0 ``professor v student``, 1 ``!professor v !student``, 2/3 ``advisedBy =>
student/professor``, 4/5 ``inPhase(+ph) => student``, 6/7 ``hasPosition(+pos)
=> professor``, 8 the publication rule, 9-12 ``advisedBy ^ hasPosition(+q)
=> inPhase(+r)`` (q, r) = (Faculty, Pre), (Faculty, Post), (emeritus, Pre),
(emeritus, Post), 13-16 the ``*inPhase`` clauses, 17-22 the unit clauses
``professor, student, advisedBy, publication, inPhase, hasPosition``.
Clauses with evidence atoms only (13-16, 20-22) are constant and left out.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np
from scipy.special import logsumexp

N_CLAUSES = 23
#: clauses with a query atom (the others keep weight 0 in learning)
RELEVANT = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 17, 18, 19)
_PAIR_CLAUSES = ((9, 0, 2), (10, 1, 2), (11, 0, 3), (12, 1, 3))   # (clause, phase, position)


def read_facts(path: str | Path) -> set[tuple[str, tuple[str, ...]]]:
    """The true ground atoms of a ``.db`` file."""
    facts = set()
    for line in Path(path).read_text().splitlines():
        line = line.strip()
        match = re.fullmatch(r"(\w+)\((.*)\)", line)
        if match:
            facts.add((match.group(1), tuple(a.strip() for a in match.group(2).split(","))))
    return facts


class UnivCLL:
    """Exact ``log P(query labels | evidence)`` of a univ database for any weights."""

    def __init__(self, facts: set) -> None:
        persons = set()
        for pred, args in facts:
            persons.update(args[1:] if pred == "publication" else
                           args if pred == "advisedBy" else args[:1])
        self.persons = sorted(persons)
        people = self.persons
        # evidence class: (Pre_Quals, Post_Quals, Faculty, Faculty_emeritus)
        self.evidence = {x: (("inPhase", (x, "Pre_Quals")) in facts,
                             ("inPhase", (x, "Post_Quals")) in facts,
                             ("hasPosition", (x, "Faculty")) in facts,
                             ("hasPosition", (x, "Faculty_emeritus")) in facts) for x in people}
        authors: dict[str, set] = {}
        for pred, args in facts:
            if pred == "publication":
                authors.setdefault(args[0], set()).add(args[1])
        self.shared = {(s, p): 0 if s == p else sum(s in a and p in a for a in authors.values())
                       for s in people for p in people}
        self.student = {x: ("student", (x,)) in facts for x in people}
        self.professor = {x: ("professor", (x,)) in facts for x in people}
        self.advised = {(s, p): ("advisedBy", (s, p)) in facts for s in people for p in people}
        self.classes = sorted(set(self.evidence.values()))
        self.class_of = {x: self.classes.index(self.evidence[x]) for x in people}
        self.sizes = [sum(self.class_of[x] == c for x in people) for c in range(len(self.classes))]
        self.components = self._components()

    def _components(self) -> list[list[str]]:
        parent = {x: x for x in self.persons}

        def root(x):
            while parent[x] != x:
                x = parent[x]
            return x

        for (s, p), k in self.shared.items():
            if k:
                parent[root(s)] = root(p)
        groups: dict[str, list[str]] = {}
        for x in self.persons:
            groups.setdefault(root(x), []).append(x)
        return list(groups.values())

    @staticmethod
    def _person(w, ev, st, pr) -> float:
        pre, post, fac, emer = ev
        return (w[0] * (pr or st) + w[1] * (not (pr and st)) + w[4] * (st or not pre)
                + w[5] * (st or not post) + w[6] * (pr or not fac) + w[7] * (pr or not emer)
                + w[17] * pr + w[18] * st)

    @staticmethod
    def _pair(w, ev_s, ev_p, shared, st, pr, adv) -> float:
        value = (w[2] * (st or not adv) + w[3] * (pr or not adv)
                 + shared * w[8] * ((not pr) or (not st) or adv) + w[19] * adv)
        for k, phase, position in _PAIR_CLAUSES:
            value += w[k] * ((not adv) or ev_s[phase] or (not ev_p[position]))
        return value

    def _summed(self, w, ev_s, ev_p, shared, st, pr) -> float:
        return float(np.logaddexp(self._pair(w, ev_s, ev_p, shared, st, pr, 0),
                                  self._pair(w, ev_s, ev_p, shared, st, pr, 1)))

    def log_score(self, w) -> float:
        """Log-potential of the training labels (up to the constant clauses)."""
        people = self.persons
        value = sum(self._person(w, self.evidence[x], self.student[x], self.professor[x])
                    for x in people)
        value += sum(self._pair(w, self.evidence[s], self.evidence[p], self.shared[s, p],
                                self.student[s], self.professor[p], self.advised[s, p])
                     for s in people for p in people)
        return float(value)

    def log_z(self, w) -> float:
        """Log partition function over the query atoms, given the evidence."""
        n_cls = len(self.classes)
        shape = tuple(k for c in range(n_cls) for k in (self.sizes[c] + 1,) * 2)  # (S_c, P_c)
        grid = np.meshgrid(*[np.arange(k) for k in shape], indexing="ij")
        energy = np.zeros(shape)
        for c, c2 in itertools.product(range(n_cls), repeat=2):
            students, professors = grid[2 * c], grid[2 * c2 + 1]
            for st, pr in itertools.product((0, 1), repeat=2):
                n_st = students if st else self.sizes[c] - students
                n_pr = professors if pr else self.sizes[c2] - professors
                energy = energy + n_st * n_pr * self._summed(
                    w, self.classes[c], self.classes[c2], 0, st, pr)
        table = np.full(shape, -np.inf)
        table[(0,) * len(shape)] = 0.0
        for comp in self.components:
            new = np.full(shape, -np.inf)
            for config in itertools.product(range(4), repeat=len(comp)):
                st = {x: v >> 1 for x, v in zip(comp, config, strict=True)}
                pr = {x: v & 1 for x, v in zip(comp, config, strict=True)}
                local = sum(self._person(w, self.evidence[x], st[x], pr[x]) for x in comp)
                for s, p in itertools.product(comp, repeat=2):
                    if self.shared[s, p]:
                        ev_s, ev_p = self.evidence[s], self.evidence[p]
                        local += (self._summed(w, ev_s, ev_p, self.shared[s, p], st[s], pr[p])
                                  - self._summed(w, ev_s, ev_p, 0, st[s], pr[p]))
                shift = [0] * len(shape)
                for x in comp:
                    shift[2 * self.class_of[x]] += st[x]
                    shift[2 * self.class_of[x] + 1] += pr[x]
                src = tuple(slice(0, n - d) for n, d in zip(shape, shift, strict=True))
                dst = tuple(slice(d, n) for n, d in zip(shape, shift, strict=True))
                new[dst] = np.logaddexp(new[dst], table[src] + local)
            table = new
        return float(logsumexp(table + energy))

    def cll(self, w) -> float:
        """Exact conditional log-likelihood of the training labels at clause weights ``w``."""
        w = np.asarray(w, dtype=np.float64)
        return self.log_score(w) - self.log_z(w)

    def penalised(self, w, prior_std: float = 2.0) -> float:
        """The CLL plus Alchemy's Gaussian log-prior (mean 0): what ``-d`` maximises."""
        w = np.asarray(w, dtype=np.float64)
        return self.cll(w) - float(np.sum(w ** 2)) / (2.0 * prior_std ** 2)
