"""Lifted BP against ground BP on symmetric problems: network sizes, CPU seconds, agreement.

Run: ``python benchmarks/bench_lifted.py [--people 320] [--repeat 1]``.

Each problem is a smokers-style program over N people with no evidence, so every
person looks alike and colour passing (``hmlv infer -lifted``) folds the ground
network into a handful of supervariables.  Two programs:

* ``repulsive``: ``-1 Friends(x,y) ^ Smokes(x) ^ Smokes(y)``, ``1 Smokes(x)``,
  ``0.5 Smokes(x) => Cancer(x)``: N**2 + 2N ground clauses; BP falls into a
  limit cycle and runs all of its ``-maxSteps`` (1000) iterations, so the
  inference dominates the run;
* ``friends``: ``0.8 Friends(x,y) ^ Smokes(x) => Smokes(y)``, ``0.5 Smokes(x)
  => Cancer(x)``, ``-1 Friends(x,y)``, ``0.3 Smokes(x)``: 2N**2 + 2N ground
  clauses; BP converges in about 30 iterations, so grounding (shared by both
  runs) weighs as much as the inference.

For each, the figures are CPU seconds (user + system) of one whole ``hmlv infer``
process (start-up, parsing, grounding, inference, writing the result), best of
``--repeat``; the sizes of the ground and the lifted network (variables +
factors); and the largest difference between the two result files (6 digits, as
Alchemy prints them).
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

PROGRAMS = {
    "repulsive": ("-1 Friends(x, y) ^ Smokes(x) ^ Smokes(y)", "1 Smokes(x)",
                  "0.5 Smokes(x) => Cancer(x)"),
    "friends": ("0.8 Friends(x, y) ^ Smokes(x) => Smokes(y)", "0.5 Smokes(x) => Cancer(x)",
                "-1 Friends(x, y)", "0.3 Smokes(x)"),
}


def write_problem(folder: Path, name: str, n_people: int) -> Path:
    """The program ``name`` over ``n_people`` people, as ``folder/name.mln``."""
    people = ", ".join(f"P{i}" for i in range(n_people))
    text = (f"person = {{{people}}}\nSmokes(person)\nCancer(person)\n"
            f"Friends(person, person)\n" + "\n".join(PROGRAMS[name]) + "\n")
    path = folder / f"{name}.mln"
    path.write_text(text)
    (folder / "empty.db").write_text("")
    return path


def cpu_run(args: list[str]) -> float:
    """CPU seconds of one ``hmlv`` process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run([sys.executable, "-c", "from hmlv.cli import main; main()", *args],
                          capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"hmlv failed: {' '.join(args)}\n{proc.stderr}")
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def read_result(path: Path) -> dict[str, float]:
    out = {}
    for line in path.read_text().splitlines():
        head, _, tail = line.rpartition(" ")
        out[head] = float(tail)
    return out


def sizes(mln: Path, db: Path) -> tuple[int, int, int, int]:
    """(ground variables, ground factors, supervariables, superfactors) of the BP network."""
    from hmlv.infer import lifted_bp
    from hmlv.infer.api import ground

    network = ground(str(mln), [str(db)], "Smokes,Cancer", prune=False)
    lifted = lifted_bp.lift(network)
    return (network.n_vars, network.n_clauses + network.n_blocks, lifted.n_supervars,
            lifted.n_superclauses + lifted.n_superblocks)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--people", type=int, default=320, help="people (N)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per method (best kept)")
    args = parser.parse_args()
    print("| problem | N | ground atoms + factors | lifted | smaller | -bp CPU s "
          "| -lifted CPU s | faster | max diff |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name in PROGRAMS:
            mln = write_problem(folder, name, args.people)
            db = folder / "empty.db"
            common = ["infer", "-i", str(mln), "-e", str(db), "-q", "Smokes,Cancer", "--quiet"]
            seconds = {}
            for method in ("-bp", "-lifted"):
                out = folder / f"{name}{method}.result"
                seconds[method] = min(cpu_run([*common, "-r", str(out), "-bp", *(
                    ["-lifted"] if method == "-lifted" else [])]) for _ in range(args.repeat))
            ground_bp = read_result(folder / f"{name}-bp.result")
            lifted = read_result(folder / f"{name}-lifted.result")
            assert ground_bp.keys() == lifted.keys()
            diff = max(abs(ground_bp[k] - lifted[k]) for k in ground_bp)
            n_vars, n_factors, n_super, n_superf = sizes(mln, db)
            print(f"| {name} | {args.people} | {n_vars:,} + {n_factors:,} | {n_super} + "
                  f"{n_superf} | {(n_vars + n_factors) / (n_super + n_superf):,.0f}x | "
                  f"{seconds['-bp']:.2f} | {seconds['-lifted']:.2f} | "
                  f"{seconds['-bp'] / seconds['-lifted']:.1f}x | {diff:.1g} |")


if __name__ == "__main__":
    main()
