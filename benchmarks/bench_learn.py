"""Weight-learning times: hmlv against Alchemy's learnwts on the univ example.

Run: ``python benchmarks/bench_learn.py [--repeat N]``.  Alchemy's figures
(user+sys CPU seconds) are read from ``../shared/bench/alchemy/TIMINGS.md``;
hmlv's are CPU seconds of ``hmlv.learn.api.learn`` (compile, ground, learn),
best of N runs after one warm-up run (numba's compiled kernels are cached).
BLAS runs single-threaded (these problems are tiny; threads only contend).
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
CONFIGS = (("d", "cg"), ("dCG", "cg"), ("dNewton", "dn"), ("dVP", "vp"), ("g", "pll"))
NE = ("advisedBy", "student", "professor")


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
    args = parser.parse_args()
    from hmlv.learn.api import learn

    mln = SHARED / "alchemy-examples" / "a1-univ.mln"
    train = SHARED / "alchemy-examples" / "a1-univ-train.db"
    if not mln.exists():
        raise SystemExit(f"{mln} is absent: the benchmark needs ../shared")
    reference = alchemy_times()
    print(f"{'config':8} {'alchemy s':>10} {'hmlv s':>8} {'ratio':>6}  {'iters':>5}  message")
    for flag, method in CONFIGS:
        ne = () if method == "pll" else NE
        learn(str(mln), [str(train)], method=method, non_evidence=ne)     # warm-up
        best, result = float("inf"), None
        for _ in range(args.repeat):
            t0 = time.process_time()
            result = learn(str(mln), [str(train)], method=method, non_evidence=ne)
            best = min(best, time.process_time() - t0)
        ref = reference.get(flag)
        ratio = f"{best / ref:6.2f}" if ref else "   n/a"
        ref_text = f"{ref:10.2f}" if ref is not None else f"{'n/a':>10}"
        print(f"{flag:8} {ref_text} {best:8.2f} {ratio}  {result.n_iter:5d}  {result.message}")
    print("ratio = hmlv / Alchemy (CPU seconds; below 1 is faster).  Alchemy -g takes 0.01 s, "
          "at its timer's resolution.")


if __name__ == "__main__":
    main()
