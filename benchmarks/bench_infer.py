"""Inference benchmark: hmlv infer beside Alchemy's timings on the shared problems (issue 3).

Runs ``hmlv infer`` on ``../shared/bench/problems/smokers-N`` with ``-bp``,
``-ms`` and ``-m`` (``mws``: ``-m -mws``, MaxWalkSAT), and on ``layer1/layer1-N``
with ``-bp``, ``-ms`` and ``-m``, two ways:

* *cold*: one ``python -m hmlv.cli infer`` subprocess per run, timed with
  ``/usr/bin/time`` when present, else ``resource.getrusage`` -- what a user of
  the CLI pays, interpreter start-up and imports included;
* *in-process*: the same run through :func:`hmlv.cli.run_infer_command`
  in this process after a warm-up run of each method (imports done, kernels
  loaded) -- what a caller of the Python API pays per call (parse, ground,
  infer, write), as ``time.process_time`` seconds.

It prints both CPU figures beside Alchemy's (``TIMINGS.md``,
``TIMINGS-large.md``, ``layer1/ALCHEMY.md``) as ratios, hmlv's peak RSS (cold
run), the largest difference of hmlv's marginals from Alchemy's result files,
the work done (``iters``: BP iterations, ``+`` when BP stopped at convergence --
Alchemy always runs ``-maxSteps``; MC-SAT samples; MaxWalkSAT flips) and, for BP,
the wall microseconds of one iteration per ground clause (``us/it/cl``: flat
when the cost per iteration grows linearly), and the 1-minute load average when
the row was measured (the machine is shared).  MAP rows add the unsatisfied
weight of the state, whether toulbar2 proved it optimal (``opt``) or the gap to
its lower bound, and Alchemy's MaxWalkSAT cost where ``TIMINGS.md`` has it.

``--big 100000,1000000`` then generates smokers-N with the shared
``gen_smokers.py`` into a temporary folder and times cold runs of
``--big-methods`` (default ``bp,m``) there: CPU seconds, peak RSS, the run's
own account (BP: iterations and convergence).

``--startup`` instead prints the start-up rows: the CPU seconds of
``--repeat`` cold ``hmlv infer`` processes on smokers-100 per method (min and
median), and the CPU seconds of MC-SAT's sampling alone by the numpy and
the numba engine on smokers-N (where :data:`hmlv.infer._mcsat_numpy.MAX_LITERALS`
comes from).

Usage::

    python benchmarks/bench_infer.py --startup [--repeat 5]
    python benchmarks/bench_infer.py [--sizes 100,1000,20000] [--methods bp,ms,m]
                                     [--layers 60,200,500] [--shared PATH]
                                     [--big 100000,1000000] [--big-methods bp,m]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FLAG = {"bp": ["-bp"], "ms": ["-ms"], "m": ["-m"], "mws": ["-m", "-mws"]}


def alchemy_table(path: Path, columns: dict[str, int]) -> dict[tuple[int, str], dict]:
    """Rows ``| N | method | ...`` of a Markdown table as {(N, method): {name: value}}."""
    out = {}
    if not path.exists():
        return out
    for line in path.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 3 or not cells[0].isdigit():
            continue
        method = {"map": "m"}.get(cells[1], cells[1])
        row = {}
        for name, idx in columns.items():
            try:
                row[name] = float(cells[idx])
            except (ValueError, IndexError):
                pass
        out[(int(cells[0]), method)] = row
    return out


def read_result(path: Path) -> dict[str, float]:
    out = {}
    if not path.exists():
        return out
    for line in path.read_text().splitlines():
        head, _, tail = line.rpartition(" ")
        try:
            out[head] = float(tail)
        except ValueError:
            continue
    return out


def run_hmlv(args: list[str], cwd: Path) -> tuple[float, float, str]:
    """(CPU seconds, peak RSS MB, stderr) of one ``hmlv infer`` subprocess."""
    cmd = [sys.executable, "-m", "hmlv.cli", "infer", *args, "--quiet"]
    timer = shutil.which("time") or ("/usr/bin/time" if os.path.exists("/usr/bin/time") else None)
    if timer:
        with tempfile.NamedTemporaryFile("r", suffix=".time") as tf:
            proc = subprocess.run([timer, "-o", tf.name, "-f", "%U %S %M", *cmd], cwd=cwd,
                                  capture_output=True, text=True)
            fields = open(tf.name).read().split()[-3:]
            user, system, rss_kb = float(fields[0]), float(fields[1]), float(fields[2])
            cpu, rss = user + system, rss_kb / 1024
    else:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        rss = after.ru_maxrss / 1024
    if proc.returncode != 0:
        raise SystemExit(f"hmlv failed ({proc.returncode}): {' '.join(args)}\n{proc.stderr}")
    return cpu, rss, proc.stderr.strip()


def run_in_process(args: list[str], cwd: Path) -> tuple[float, object]:
    """CPU seconds of one ``hmlv infer`` run through the Python API in this process,
    and what the run returned (a ``CommandRun``)."""
    from hmlv.cli import infer_flags_class, run_infer_command

    flags = infer_flags_class().parse([*args, "--quiet"])
    here = os.getcwd()
    os.chdir(cwd)
    try:
        start = time.process_time()
        with contextlib.redirect_stderr(io.StringIO()):
            run = run_infer_command(flags)
        return time.process_time() - start, run
    finally:
        os.chdir(here)


def work(run) -> tuple[str, str]:
    """(iterations, inference microseconds per iteration per ground clause) of a run.

    Iterations are ``InferenceResult.n_iter`` (BP: iterations, with ``+`` when it
    stopped at convergence before ``-maxSteps``; MC-SAT: samples; MaxWalkSAT: flips).
    The per-iteration figure (BP only) is wall time of the inference step alone.
    """
    res, net = run.result, run.network
    if res.n_iter is None:
        return "-", "-"
    iters = f"{res.n_iter}{'+' if res.method == 'bp' and res.converged else ''}"
    if res.method != "bp" or not res.n_iter or not net.n_clauses:
        return iters, "-"
    per = res.timings.get("infer", 0.0) / res.n_iter / net.n_clauses * 1e6
    return iters, f"{per:.3f}"


def load() -> str:
    try:
        return f"{os.getloadavg()[0]:.1f}"
    except OSError:
        return "-"


def max_diff(got: dict[str, float], want: dict[str, float]) -> tuple[float, int]:
    common = [a for a in want if a in got]
    if not common:
        return float("nan"), 0
    return max(abs(got[a] - want[a]) for a in common), len(common)


def ratio(a: float | None, b: float | None) -> str:
    if a is None or b is None or b == 0:
        return "-"
    return f"{a / b:.3g}"


def fmt(x: float | None, spec: str = ".3g") -> str:
    return "-" if x is None else format(x, spec)


def alchemy_map_costs(path: Path) -> dict[int, float]:
    """Alchemy's MaxWalkSAT cost per N (``... flips, cost 203.5`` in ``TIMINGS.md``)."""
    out = {}
    if path.exists():
        for line in path.read_text().splitlines():
            found = re.match(r"\|\s*(\d+)\s*\|\s*map\s*\|.*flips, cost ([0-9.]+)", line)
            if found:
                out[int(found.group(1))] = float(found.group(2))
    return out


def map_note(err: str, alchemy_cost: float | None = None) -> str:
    """``  [weight, opt|gap x %, Alchemy weight]`` from a MAP run's summary line, else ''."""
    weight = re.search(r"total weight of unsatisfied clauses ([0-9.e+-]+)", err)
    if not weight:
        return ""
    gap = re.search(r"gap ([0-9.e+-]+) %", err)
    how = ("opt" if "proven optimum" in err else f"gap {gap.group(1)} %" if gap
           else "unproven")
    alch = "" if alchemy_cost is None else f", Alchemy {alchemy_cost:g}"
    return f"  [{weight.group(1)}, {how}{alch}]"


def big_rows(shared: Path, sizes: list[int], methods: list[str], tmp: Path) -> None:
    """Cold runs on generated smokers-N (``gen_smokers.py``) of ``sizes`` people."""
    script = shared / "bench" / "problems" / "gen_smokers.py"
    if not script.exists():
        print(f"{script} is absent; no generated sizes", file=sys.stderr)
        return
    folder = tmp / "big"
    folder.mkdir(exist_ok=True)
    shutil.copy(script, folder / "gen_smokers.py")
    print("generated smokers-N: cold runs (CPU = user+sys seconds, peak RSS MB)")
    print(f"{'N':>8} {'method':>6} {'cold CPU':>9} {'hmlv MB':>8} {'load':>5}  account")
    for n in sizes:
        subprocess.run([sys.executable, "gen_smokers.py", str(n)], cwd=folder, check=True)
        for method in methods:
            args = ["-i", f"smokers-{n}.mln", "-e", f"smokers-{n}.db", "-r",
                    str(folder / f"s{n}.{method}.result"), "-q", "Smokes,Cancer", *FLAG[method]]
            cpu, rss, err = run_hmlv(args, folder)
            account = err.splitlines()[-1] if err else ""
            print(f"{n:>8} {method:>6} {cpu:>9.2f} {rss:>8.0f} {load():>5}  {account}",
                  flush=True)
        for name in (f"smokers-{n}.mln", f"smokers-{n}.db"):
            (folder / name).unlink()


def warm_up(problems: Path, tmp: Path) -> None:
    """One tiny run per method, cold and in-process, and one MC-SAT run by numba, so
    that numba's compile cache is filled and this process has imported and loaded
    everything before timing."""
    for m in FLAG.values():
        args = ["-i", "smokers-10.mln", "-e", "smokers-10.db", "-r", str(tmp / "w.result"),
                "-q", "Smokes,Cancer", *m]
        run_hmlv(args, problems)
        _, run = run_in_process(args, problems)
    # smokers-10 takes MC-SAT's numpy engine: load (and cache) the numba kernels too
    import numpy as np

    from hmlv.infer import mcsat

    mcsat.run(run.network, None, mcsat.Options(engine="numba", max_steps=10),
              np.random.default_rng(0))


def startup_rows(problems: Path, tmp: Path, repeat: int) -> None:
    """Cold CPU seconds on smokers-100 (min / median of ``repeat``) and MC-SAT's engines."""
    import statistics

    print(f"smokers-100 start-up: CPU seconds (user+sys) of one cold hmlv infer process, "
          f"{repeat} runs")
    print(f"{'method':>6} {'min':>6} {'median':>7} {'load':>5}")
    for method in ("bp", "ms", "m"):
        args = ["-i", "smokers-100.mln", "-e", "smokers-100.db", "-r", str(tmp / "s.result"),
                "-q", "Smokes,Cancer", *FLAG[method]]
        cpus = [run_hmlv(args, problems)[0] for _ in range(repeat)]
        print(f"{method:>6} {min(cpus):>6.2f} {statistics.median(cpus):>7.2f} {load():>5}",
              flush=True)
    import numpy as np

    from hmlv.infer import mcsat
    from hmlv.infer._sat_common import prepare

    print()
    print("MC-SAT sampling alone (mcsat.run, CPU seconds, Alchemy's 100 + 1000 steps; "
          "numba kernels loaded already by the warm-up)")
    print(f"{'N':>6} {'literals':>8} {'numpy':>7} {'numba':>7}")
    for n in (100, 200, 500, 1000):
        _, run = run_in_process(["-i", f"smokers-{n}.mln", "-e", f"smokers-{n}.db", "-r",
                                 str(tmp / "s.result"), "-q", "Smokes,Cancer", "-bp"], problems)
        row = []
        for engine in ("numpy", "numba"):
            start = time.process_time()
            mcsat.run(run.network, None, mcsat.Options(engine=engine), np.random.default_rng(0))
            row.append(time.process_time() - start)
        print(f"{n:>6} {prepare(run.network).lits.size:>8} {row[0]:>7.3f} {row[1]:>7.3f}",
              flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="100,200,500,1000,2000,5000,10000,20000")
    ap.add_argument("--methods", default="bp,ms,m")
    ap.add_argument("--layers", default="60,200,500")
    ap.add_argument("--shared", default=str(REPO.parent / "shared"))
    ap.add_argument("--big", default="", help="generated smokers sizes, e.g. 100000,1000000")
    ap.add_argument("--big-methods", default="bp,m")
    ap.add_argument("--startup", action="store_true",
                    help="only the start-up rows (smokers-100 cold CPU, MC-SAT engines)")
    ap.add_argument("--repeat", type=int, default=5, help="cold runs per method (--startup)")
    opts = ap.parse_args(argv)
    shared = Path(opts.shared)
    problems = shared / "bench" / "problems"
    alchemy = shared / "bench" / "alchemy"
    if not problems.exists():
        print(f"{problems} is absent; nothing to benchmark", file=sys.stderr)
        return 1
    small = alchemy_table(alchemy / "TIMINGS.md", {"cpu": 4, "rss": 5})
    alchemy_cost = alchemy_map_costs(alchemy / "TIMINGS.md")
    large = alchemy_table(alchemy / "TIMINGS-large.md", {"cpu": 3, "rss": 4})
    ref = {**small, **large}
    layer_ref = alchemy_table(problems / "layer1" / "ALCHEMY.md", {"cpu": 3, "rss": 4,
                                                                   "clauses": 5})
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        warm_up(problems, tmp)
        if opts.startup:
            startup_rows(problems, tmp, opts.repeat)
            return 0
        print("smokers-N: hmlv infer -q Smokes,Cancer (CPU = user+sys seconds; cold = "
              "one CLI process, inproc = one API call after warm-up; ratio = hmlv/Alchemy)")
        print(f"{'N':>6} {'method':>6} {'cold CPU':>9} {'inproc':>7} {'Alch CPU':>9} "
              f"{'r.cold':>7} {'r.inpr':>7} {'hmlv MB':>8} {'Alch MB':>8} {'BP maxdiff':>12} "
              f"{'iters':>8} {'us/it/cl':>8} {'load':>5}  ground atoms/clauses  [MAP weight, "
              "optimum or gap, Alchemy's MAP weight]")
        for n in [int(x) for x in opts.sizes.split(",") if x]:
            for method in [m for m in opts.methods.split(",") if m]:
                out = tmp / f"s{n}.{method}.result"
                args = ["-i", f"smokers-{n}.mln", "-e", f"smokers-{n}.db", "-r", str(out),
                        "-q", "Smokes,Cancer", *FLAG[method]]
                cpu, rss, err = run_hmlv(args, problems)
                inproc, run = run_in_process(args, problems)
                iters, per = work(run)
                a = ref.get((n, method), {})
                diff = ""
                if method == "bp":
                    d, k = max_diff(read_result(out),
                                    read_result(alchemy / "results" / f"smokers-{n}.bp.result"))
                    diff = f"{d:.3g} ({k})"
                sizes = re.search(r"(\d+) ground atoms, (\d+) ground clauses", err)
                size = f"{sizes.group(1)}/{sizes.group(2)}" if sizes else ""
                print(f"{n:>6} {method:>6} {cpu:>9.2f} {inproc:>7.3f} {fmt(a.get('cpu')):>9} "
                      f"{ratio(cpu, a.get('cpu')):>7} {ratio(inproc, a.get('cpu')):>7} "
                      f"{rss:>8.0f} {fmt(a.get('rss')):>8} {diff:>12} {iters:>8} {per:>8} "
                      f"{load():>5}  {size}{map_note(err, alchemy_cost.get(n))}", flush=True)
        print()
        print("layer1-N: hmlv infer -q lstructure (Alchemy grounds every pair)")
        print(f"{'N':>6} {'method':>6} {'cold CPU':>9} {'inproc':>7} {'Alch CPU':>9} "
              f"{'r.cold':>7} {'r.inpr':>7} {'hmlv MB':>8} {'Alch MB':>8} {'maxdiff':>12} "
              f"{'iters':>8} {'us/it/cl':>8} {'load':>5}  ground atoms/clauses  [MAP weight, "
              "optimum or gap]")
        layer_dir = problems / "layer1"
        for n in [int(x) for x in opts.layers.split(",") if x]:
            for method in ("bp", "ms", "m"):
                out = tmp / f"l{n}.{method}.result"
                args = ["-i", f"layer1-{n}.mln", "-e", f"layer1-{n}.db", "-r", str(out),
                        "-q", "lstructure", *FLAG[method]]
                cpu, rss, err = run_hmlv(args, layer_dir)
                inproc, run = run_in_process(args, layer_dir)
                iters, per = work(run)
                a = layer_ref.get((n, method), {})
                want = read_result(alchemy / "results" / "layer1" / f"layer1-{n}.{method}.result")
                d, k = max_diff(read_result(out), want)
                diff = f"{d:.3g} ({k})" if k else "-"
                sizes = re.search(r"(\d+) ground atoms, (\d+) ground clauses", err)
                size = f"{sizes.group(1)}/{sizes.group(2)}" if sizes else ""
                print(f"{n:>6} {method:>6} {cpu:>9.2f} {inproc:>7.3f} {fmt(a.get('cpu')):>9} "
                      f"{ratio(cpu, a.get('cpu')):>7} {ratio(inproc, a.get('cpu')):>7} "
                      f"{rss:>8.0f} {fmt(a.get('rss')):>8} {diff:>12} {iters:>8} {per:>8} "
                      f"{load():>5}  {size}{map_note(err)}", flush=True)
        if opts.big:
            print()
            big_rows(shared, [int(x) for x in opts.big.split(",") if x],
                     [m for m in opts.big_methods.split(",") if m], tmp)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
