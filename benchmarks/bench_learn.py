"""Weight-learning times and held-out quality: hmlv against Alchemy's learnwts on univ.

Run: ``python benchmarks/bench_learn.py [--repeat N] [--seeds 1,2]``.  Alchemy's
figures (user+sys CPU seconds) are read from ``../shared/bench/alchemy/TIMINGS.md``;
hmlv's are CPU seconds of ``hmlv.learn.api.learn`` (compile, ground, learn),
best of N runs after one warm-up run (numba's compiled kernels are cached).
BLAS runs single-threaded (these problems are tiny; threads only contend).

The second table scores the learned weights on ``a1-univ-test.db``: the
conditional log-likelihood of the 24 query atoms averaged over atoms, with
exact marginals, for Alchemy's learned ``.mln`` and for hmlv's at the default
seed and the ``--seeds`` given.  ``+ss`` rows use ``sampler="samplesat"``
(Alchemy's per-iteration SampleSAT-style MC-SAT) instead of persistent chains;
``dVP+mcsat`` is ``--vp-mcsat`` (expected counts, as Alchemy's ``-dVP``);
``d+last`` returns the last CG iterate (``--last-iterate``, as Alchemy) instead
of the mean of the second half.  With ``--objective`` a third table gives each
weight file's penalised conditional log-likelihood on the *training* data (the
objective ``-d`` maximises), computed exactly by ``tests/learn/univ_exact.py``.
"""

from __future__ import annotations

import os

# the learning problems are small: multi-threaded BLAS only adds contention (set before numpy)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import re  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
CONFIGS = (("d", "cg", {}), ("dCG", "cg", {}), ("dNewton", "dn", {}),
           ("dVP", "vp", {}), ("dVP+mcsat", "vp", {"vp_inference": "mcsat"}), ("g", "pll", {}),
           ("d+ss", "cg", {"sampler": "samplesat"}), ("dNewton+ss", "dn", {"sampler": "samplesat"}),
           ("d+last", "cg", {"average_iterates": False}))
NE = ("advisedBy", "student", "professor")
TRUE = {"professor(Gail)", "professor(Glen)", "student(Hanna)", "student(Ivy)",
        "advisedBy(Hanna,Gail)", "advisedBy(Ivy,Glen)"}


def test_cll(mln_path: Path) -> float:
    """Per-atom conditional log-likelihood of the univ test labels (exact marginals)."""
    import numpy as np

    from hmlv.infer.api import infer

    test_db = SHARED / "alchemy-examples" / "a1-univ-test.db"
    result = infer(str(mln_path), [str(test_db)], ",".join(NE), method="exact")
    p = np.clip(result.query_marginals, 1e-4, 1 - 1e-4)
    label = np.array([a in TRUE for a in result.query_atoms])
    return float(np.mean(np.where(label, np.log(p), np.log(1 - p))))


def alchemy_times() -> dict[str, float]:
    """learnwts config -> user+sys seconds, from the TIMINGS.md table."""
    text = (SHARED / "bench" / "alchemy" / "TIMINGS.md").read_text()
    out = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 5 and cells[1].startswith("`") and re.fullmatch(r"[\w]+", cells[0]):
            try:
                out[cells[0]] = float(cells[4])
            except ValueError:
                continue
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seeds", default="1,2", help="extra seeds for the CLL table")
    parser.add_argument("--objective", action="store_true",
                        help="also print the exact penalised training CLL of every weight file")
    parser.add_argument("--skip-times", action="store_true", help="only the quality tables")
    args = parser.parse_args()
    import tempfile

    from hmlv.learn.api import learn
    from hmlv.learn.writer import write_learned_mln

    mln = SHARED / "alchemy-examples" / "a1-univ.mln"
    train = SHARED / "alchemy-examples" / "a1-univ-train.db"
    if not mln.exists():
        raise SystemExit(f"{mln} is absent: the benchmark needs ../shared")
    reference = alchemy_times()
    if not args.skip_times:
        print_times(mln, train, reference, args.repeat)
    seeds = [None, *(int(x) for x in args.seeds.split(",") if x.strip())]
    exact = None
    if args.objective:
        import sys

        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "learn"))
        from univ_exact import UnivCLL, read_facts

        exact = UnivCLL(read_facts(train))
    print()
    print("test CLL per atom (a1-univ-test.db, exact marginals; higher is better)"
          + ("; [penalised training CLL]" if exact else ""))
    print(f"{'config':11} {'alchemy':>8}  " + "  ".join(f"{'seed ' + str(s or 'dflt'):>10}"
                                                        for s in seeds))
    with tempfile.TemporaryDirectory() as tmp:
        for flag, method, extra in CONFIGS:
            ne = () if method == "pll" else NE
            alchemy_mln = SHARED / "bench" / "alchemy" / "results" / \
                f"univ-learned-{flag.split('+')[0]}.mln"
            ref = f"{test_cll(alchemy_mln):8.4f}" if alchemy_mln.exists() else f"{'n/a':>8}"
            if exact is not None and alchemy_mln.exists():
                ref += f" [{exact.penalised(file_weights(alchemy_mln)):.3f}]"
            cells = []
            for seed in seeds:
                result = learn(str(mln), [str(train)], method=method, non_evidence=ne,
                               seed=seed, **extra)
                out = Path(tmp) / f"{flag}-{seed}.mln"
                write_learned_mln(out, result.models[0], result)
                cell = f"{test_cll(out):10.4f}"
                if exact is not None:
                    cell += f" [{exact.penalised(result.clause_weights[0]):.3f}]"
                cells.append(cell)
            print(f"{flag:11} {ref}  " + "  ".join(cells))


def file_weights(path: Path):
    """The weight of every clause line of a learned ``.mln``, in file order."""
    import numpy as np

    return np.array([float(m.group(1)) for m in
                     (re.match(r"^(-?\d[\d.e+-]*)\s+\S", line)
                      for line in path.read_text().splitlines()) if m])


def print_times(mln: Path, train: Path, reference: dict, repeat: int) -> None:
    """The timing table: hmlv's best CPU seconds against Alchemy's, per config."""
    from hmlv.learn.api import learn

    print(f"{'config':11} {'alchemy s':>10} {'hmlv s':>8} {'ratio':>6}  {'iters':>5}  message")
    for flag, method, extra in CONFIGS:
        ne = () if method == "pll" else NE
        learn(str(mln), [str(train)], method=method, non_evidence=ne, **extra)     # warm-up
        best, result = float("inf"), None
        for _ in range(repeat):
            t0 = time.process_time()
            result = learn(str(mln), [str(train)], method=method, non_evidence=ne, **extra)
            best = min(best, time.process_time() - t0)
        ref = reference.get(flag.split("+")[0])
        ratio = f"{best / ref:6.2f}" if ref else "   n/a"
        ref_text = f"{ref:10.2f}" if ref is not None else f"{'n/a':>10}"
        print(f"{flag:11} {ref_text} {best:8.2f} {ratio}  {result.n_iter:5d}  {result.message}")
    print("ratio = hmlv / Alchemy (CPU seconds; below 1 is faster).  Alchemy -g takes 0.01 s, "
          "at its timer's resolution.")


if __name__ == "__main__":
    main()
