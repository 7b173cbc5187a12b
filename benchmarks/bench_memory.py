"""The memory guard's estimate beside the measured peak of ``hmlv infer`` (issue 14).

Runs each problem in its own process under ``/usr/bin/time -v`` and prints the
guard's predicted peak (``network.stats['memory_estimate']``, with its parts:
resident memory when grounding started, ground literals kept, largest join in
cells), the measured maximum resident set size, and their ratio.  Problems:
smokers-N and layer1-N from ``bench/problems`` of ``--shared`` (when present), the
layers of the thesis hierarchy in ``db/synthetic-two-squares`` (as ``hmlv
detect --keep-layers`` wrote them), and the transitive closure
``R(a,b) ^ R(b,c) => R(a,c)`` over N constants.

Usage::

    python benchmarks/bench_memory.py [--sizes 100,1000,10000] [--layers 60,200]
                                      [--closure 60,100,150] [--methods bp,ms]
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

SHARED = Path(__file__).resolve().parents[1] / ".." / "shared"

_RUN = """
import json, sys
from hmlv.infer.api import run_infer_command
from hmlv.infer.options import parse_alchemy_args
run = run_infer_command(parse_alchemy_args(sys.argv[1:]))
s = run.network.stats
print("STATS " + json.dumps({k: s[k] for k in s if k.startswith("memory")}))
"""


def measure(args: list[str]) -> tuple[dict, int]:
    """(guard figures, max RSS in bytes) of one ``infer`` run in a fresh process."""
    proc = subprocess.run(["/usr/bin/time", "-v", sys.executable, "-c", _RUN, *args],
                          capture_output=True, text=True, check=False)
    found = re.search(r"^STATS (.*)$", proc.stdout, re.M)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
    if found is None or rss is None:
        raise RuntimeError(f"run failed: {' '.join(args)}\n{proc.stderr[-2000:]}")
    return json.loads(found.group(1)), int(rss.group(1)) * 1024


def closure_problem(folder: Path, n: int) -> list[str]:
    """Files of the transitive-closure problem over ``n`` constants; its infer flags."""
    mln = folder / f"closure-{n}.mln"
    names = ", ".join(f"C{i}" for i in range(n))
    mln.write_text(f"p = {{{names}}}\nR(p, p)\n1 R(a, b) ^ R(b, c) => R(a, c)\n")
    db = folder / "empty.db"
    db.write_text("")
    return ["-i", str(mln), "-e", str(db), "-q", "R"]


def layer_problems() -> list[tuple[str, list[str]]]:
    """Layers of the thesis hierarchy as ``hmlv detect --keep-layers`` wrote them (db/)."""
    root = Path(__file__).resolve().parents[1] / "db" / "synthetic-two-squares"
    cases = []
    for cmd in sorted(root.glob("layer*.cmd")):
        words = cmd.read_text().split()[2:]  # drop "hmlv infer"
        flags = []
        skip = False
        for i, word in enumerate(words):
            if skip:
                skip = False
                continue
            if word in ("-r", "-bp", "-ms"):
                skip = word == "-r"
                continue
            flags.append(str(root / word) if i and words[i - 1] in ("-i", "-e") else word)
        cases.append((f"thesis-{cmd.stem}", flags))
    return cases


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="100,1000,10000")
    parser.add_argument("--layers", default="60,200")
    parser.add_argument("--closure", default="60,100,150")
    parser.add_argument("--methods", default="bp,ms")
    parser.add_argument("--shared", type=Path, default=SHARED)
    args = parser.parse_args(argv)
    problems = args.shared / "bench" / "problems"
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cases: list[tuple[str, list[str]]] = []
        for n in filter(None, args.sizes.split(",")):
            mln = problems / f"smokers-{n}.mln"
            if mln.is_file():
                cases.append((f"smokers-{n}", ["-i", str(mln), "-e",
                                               str(problems / f"smokers-{n}.db"),
                                               "-q", "Smokes,Cancer"]))
        for n in filter(None, args.layers.split(",")):
            mln = problems / "layer1" / f"layer1-{n}.mln"
            if mln.is_file():
                cases.append((f"layer1-{n}", ["-i", str(mln), "-e",
                                              str(problems / "layer1" / f"layer1-{n}.db"),
                                              "-q", "lstructure"]))
        cases.extend(layer_problems())
        for n in filter(None, args.closure.split(",")):
            cases.append((f"closure-{n}", closure_problem(folder, int(n))))
        print(f"{'problem':<16} {'method':<6} {'estimate MB':>11} {'peak MB':>8} "
              f"{'ratio':>6} {'resident MB':>11} {'literals':>10} {'step cells':>11}")
        for name, flags in cases:
            for method in filter(None, args.methods.split(",")):
                out = folder / "out.result"
                figures, peak = measure([*flags, "-r", str(out), f"-{method}",
                                         "-maxSteps", "20", "--quiet"])
                estimate = figures["memory_estimate"]
                rows.append((name, method, estimate, peak))
                print(f"{name:<16} {method:<6} {estimate / 2**20:>11.0f} {peak / 2**20:>8.0f} "
                      f"{estimate / peak:>6.2f} {figures['memory_resident'] / 2**20:>11.0f} "
                      f"{figures['memory_literals']:>10} {figures['memory_largest_step']:>11}",
                      flush=True)
    worst = max((max(e / p, p / e) for _, _, e, p in rows), default=1.0)
    print(f"largest factor between estimate and peak: {worst:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
