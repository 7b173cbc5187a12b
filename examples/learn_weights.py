"""Learn the weights of Friends and Smokers from one training database.

Usage::

    python examples/learn_weights.py

Writes an ``.mln`` without weights and a training ``.db`` into a temporary
folder, learns the weights generatively (pseudo-likelihood, Alchemy's
``learnwts -g``) and discriminatively (scaled conjugate gradient, ``-d`` with
``-ne Smokes,Cancer``), and prints one line per learned clause::

    clause                                        pll        cg

Nothing is written into the repository.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import hmlv

PROGRAM = """\
person = {Anna, Bob, Chris, Dan}
Smokes(person)
Cancer(person)
Friends(person, person)

Smokes(x) => Cancer(x)
Friends(x, y) => (Smokes(x) <=> Smokes(y))
"""

TRAINING = """\
Friends(Anna, Bob)
Friends(Bob, Anna)
Friends(Chris, Dan)
Friends(Dan, Chris)
Smokes(Anna)
Smokes(Bob)
Cancer(Anna)
Cancer(Bob)
"""


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        mln, db = Path(tmp, "smokers.mln"), Path(tmp, "train.db")
        mln.write_text(PROGRAM)
        db.write_text(TRAINING)
        pll = hmlv.learn(mln, [db], method="pll")
        cg = hmlv.learn(mln, [db], method="cg", non_evidence=["Smokes", "Cancer"])
    model = pll.models[0]
    print(f"{'formula':<44}{'pll':>10}{'cg':>10}")
    # a formula's weight is the sum of the weights of its CNF clauses (as learnwts writes it);
    # the unit clauses Smokes(a1), Cancer(a1), Friends(a1,a2) are added by learnwts
    for i, info in enumerate(model.formulas):
        clauses = [c for c, clause in enumerate(model.clauses) if clause.formulas == (i,)]
        w_pll = sum(pll.clause_weights[0][c] for c in clauses)
        w_cg = sum(cg.clause_weights[0][c] for c in clauses)
        print(f"{info.text:<44}{w_pll:>10.4f}{w_cg:>10.4f}")
    print(f"pll: {pll.n_iter} iterations, {pll.message}")
    print(f"cg: {cg.n_iter} iterations, {cg.message}")


if __name__ == "__main__":
    main()
