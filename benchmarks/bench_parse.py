"""Parse speed of the language front end.

Generates, in a temporary folder, a 200,000-line ``.db`` and a 2,000-formula
``.mln``, then prints the seconds each takes to parse (best of three), and the
time to compile the model with the evidence.  Target: under 2 s for the ``.db``.

Run: ``python benchmarks/bench_parse.py``
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from hmlv.ground.compile import compile_program
from hmlv.lang.api import load_db, load_mln, parse_db


def write_files(folder: Path, db_lines: int = 200_000, formulas: int = 2_000) -> tuple[Path, Path]:
    """Write the generated ``bench.mln`` and ``bench.db``; return their paths."""
    rng = np.random.default_rng(7)
    people = 500
    preds = [f"P{i}" for i in range(20)]
    mln = ["person = {" + ", ".join(f"C{i}" for i in range(people)) + "}", ""]
    mln += [f"{p}(person, person)" for p in preds]
    mln += ["Smokes(person)", "Cancer(person)", ""]
    for i in range(formulas):
        a, b, c = rng.choice(preds, 3)
        w = rng.normal()
        mln.append(f"{w:.4f} {a}(x,y) ^ {b}(y,z) => {c}(x,z) v Smokes(x)  // formula {i}")
    mln_path = folder / "bench.mln"
    mln_path.write_text("\n".join(mln) + "\n")
    lines = []
    for i in range(db_lines):
        pred = preds[i % len(preds)]
        x, y = rng.integers(0, people, 2)
        sign = "!" if i % 7 == 0 else ""
        lines.append(f"{sign}{pred}(C{x}, C{y})")
    db_path = folder / "bench.db"
    db_path.write_text("\n".join(lines) + "\n")
    return mln_path, db_path


def best_of(fn, repeats: int = 3) -> tuple[float, object]:
    best, value = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - start)
    return best, value


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        mln_path, db_path = write_files(Path(tmp))
        load_mln(mln_path)  # build the lark parsers once
        db_s, db = best_of(lambda: load_db(db_path))
        mln_s, program = best_of(lambda: load_mln(mln_path))
        comp_s, result = best_of(lambda: compile_program(load_mln(mln_path), [db]), 1)
        print(f"db  parse: {db_s:.3f} s for {len(db.atoms)} lines (target < 2 s)")
        print(f"mln parse: {mln_s:.3f} s for {len(program.formulas)} formulas")
        print(
            f"compile (parse + CNF + 200k evidence): {comp_s:.3f} s, "
            f"{len(result.model.clauses)} clauses"
        )
        small = load_mln(mln_path)
        compile_program(small, [db])
        again_s, _ = best_of(lambda: compile_program(small, [db]), 3)
        print(f"compile again with cached CNF: {again_s:.3f} s")
        small_path = Path(tmp) / "small.mln"
        small_path.write_text(
            "line = {L1, L2, L3}\nisLine(line)\nisPerpendicular(line, line)\n"
            "lstructure(line, line)\n"
            "2 isLine(x) ^ isLine(y) ^ isPerpendicular(x,y) => lstructure(x,y)\n"
            "-1 lstructure(x,y)\nlstructure(x,y) => isPerpendicular(x,y).\n"
        )
        small = load_mln(small_path)
        runs = 1000
        start = time.perf_counter()
        for i in range(runs):
            evidence = parse_db(f"isLine(L{i % 3 + 1})\nisPerpendicular(L1, L{i % 5 + 2})\n")
            compile_program(small, [evidence], soft_evidence=[("isLine", (f"L{i % 7}",), 1.5)])
        per_call = (time.perf_counter() - start) / runs * 1000
        print(f"small model + fresh .db + soft evidence: {per_call:.3f} ms per compile")


if __name__ == "__main__":
    main()
