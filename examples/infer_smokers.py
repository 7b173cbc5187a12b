"""Friends and Smokers: marginals by exact enumeration, belief propagation and MC-SAT.

Usage::

    python examples/infer_smokers.py

Writes a tiny ``smokers.mln`` / ``smokers.db`` into a temporary folder, runs
:func:`hmlv.infer` with three methods and prints one line per query atom::

    atom            exact      bp   mcsat
    Smokes(Bob)  0.590445 0.610139 ...

Nothing is written into the repository.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import hmlv

PROGRAM = """\
// Friends and Smokers (Richardson and Domingos)
person = {Anna, Bob, Chris, Dan}
Smokes(person)
Cancer(person)
Friends(person, person)

1.5 Smokes(x) => Cancer(x)
1.1 Friends(x, y) => (Smokes(x) <=> Smokes(y))
"""

EVIDENCE = """\
Smokes(Anna)
!Smokes(Dan)
Friends(Anna, Bob)
Friends(Bob, Anna)
Friends(Bob, Chris)
Friends(Chris, Bob)
"""

METHODS = ("exact", "bp", "mcsat")


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        mln, db = Path(tmp, "smokers.mln"), Path(tmp, "smokers.db")
        mln.write_text(PROGRAM)
        db.write_text(EVIDENCE)
        results = {m: hmlv.infer(mln, [db], queries="Smokes,Cancer", method=m, seed=1)
                   for m in METHODS if m != "mcsat"}
        # MC-SAT's Options fields are keywords: 10000 samples instead of Alchemy's 1000
        results["mcsat"] = hmlv.infer(mln, [db], queries="Smokes,Cancer", method="mcsat",
                                      seed=1, max_steps=10000)
    atoms = results["exact"].query_atoms
    print(f"{'atom':<14}" + "".join(f"{m:>10}" for m in METHODS))
    for atom in atoms:
        row = "".join(f"{results[m].marginal_map()[atom]:>10.6f}" for m in METHODS)
        print(f"{atom:<14}{row}")


if __name__ == "__main__":
    main()
