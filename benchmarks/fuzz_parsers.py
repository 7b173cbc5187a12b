"""Fuzz the .mln / .db readers: only HmlvError may escape, and no input may take long.

Each input is a mutated program and evidence file (seeded from the compat cases
in the ``compat/*/`` folders of ``--shared`` when present, and from built-in seeds),
read and compiled in this process exactly as ``hmlv check -e`` does
(:func:`check_texts`).  Mutations: byte flips, deletions, duplications, inserted
unicode, long lines, deep nesting, huge numbers, NaN/inf, a byte-order mark,
CRLF line ends, NUL bytes, and splices of one seed into another.

The script counts inputs that raise an exception other than
:class:`hmlv.errors.HmlvError` and inputs whose reading took over ``--slow``
CPU seconds (``time.process_time``, so a loaded machine does not count), and
prints one example of each kind (``--save DIR`` writes them out).  Exit status 1
when either count is not zero.

Usage::

    nice python benchmarks/fuzz_parsers.py [-n 100000] [--seed 1] [--slow 2] [--jobs 2]
                                           [--shared PATH] [--save DIR]

``--jobs N`` splits the inputs over N worker processes (seeds spawned from
``--seed``) and sums their counts.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from hmlv.errors import HmlvError

#: built-in seeds (program, evidence): every construct of the language at least once
BUILTIN_SEEDS: tuple[tuple[str, str], ...] = (
    ("""/* a model */
person = {Anna, Bob, "c d"}
num = {1, ..., 3}
Smokes(person)
Cancer(person)
Friends(person, person)
Wears(person, num!)
person motherOf(person)
Alarm
1.5 Smokes(x) => Cancer(x) v EXIST y Friends(x, y)
-0.5 Friends(x,y) ^ Smokes(x) =>
  Smokes(y)
Smokes(x) ^ !Friends(x, Anna).
2 x = y v x != y => Friends(x, y)
1 Wears(x, +n) v *Smokes(x) v Alarm
0.3 Smokes(motherOf(x)) <=> FORALL z Friends(z, x)
1 Wears(x, n) ^ n > 1 ^ greaterThanEq(n, 2) v Wears(x, succ(n)) v Wears(x, n * 2 % 3)
2.5. [Smokes(x) ^ Cancer(x)]
""", """Smokes(Anna)
!Friends(Anna, Bob)  // comment
?Smokes(Bob)
Wears(Anna, 2)
Anna = motherOf(Bob)
Alarm
Cancer(Bob) 0.7
/* block
comment */
"""),
    ("""// smokers
person = {A, B, C, D}
Smokes(person)
Cancer(person)
Friends(person, person)
1.5 Smokes(x) => Cancer(x)
1.1 Friends(x, y) => (Smokes(x) <=> Smokes(y))
-1 Friends(x, x)
""", """Friends(A, B)
Friends(B, C)
Smokes(A)
!Cancer(D)
"""),
    ("""#include "missing.mln"
t = {1, ..., 5}
Next(t, t)
Even(t)
1 Next(a, b) ^ Even(a) => !Even(b)
0.5 EXIST b Next(a, b)
""", """Next(1, 2)
Next(2, 3)
Even(2)
"""),
)

_UNICODE = ("é", "ß", "\u00a0", "\u2028", "\u200b", "🙂", "\ufeff", "Ω", "\udcff")
_NUMBERS = ("1e400", "-1e400", "1e308", "99999999999999999999999999", "NaN", "nan", "inf",
            "-inf", "1.x", "2.5.1", "0x10", "1e", "1e-400", "-0", "00012", "1" * 5000)
_NEST = ("!", "EXIST x ", "FORALL y ", "(", "[", "P(x) => ", "P(x) <=> ", "f(", "x + ")


def _seeds(shared: Path | None) -> list[tuple[str, str]]:
    """The built-in seeds and, when present, every compat case's prog.mln / ev.db."""
    seeds = list(BUILTIN_SEEDS)
    compat = shared / "compat" if shared is not None else None
    if compat is not None and compat.is_dir():
        for case in sorted(compat.iterdir()):
            prog = case / "prog.mln"
            if not prog.is_file():
                continue
            ev = case / "ev.db"
            db = ev.read_text(encoding="utf-8", errors="replace") if ev.is_file() else ""
            seeds.append((prog.read_text(encoding="utf-8", errors="replace"), db))
    return seeds


#: number of mutation operators of :func:`mutate_once`
N_KINDS = 15


def mutate_once(text: str, rng: np.random.Generator, other: str, kind: int | None = None) -> str:
    """One random mutation of ``text`` (``other``: a second seed to splice from).

    ``kind`` (0 .. :data:`N_KINDS` - 1) picks the operator; by default ``rng`` does.
    """
    n = len(text)
    at = int(rng.integers(0, n + 1))
    kind = int(rng.integers(0, N_KINDS)) if kind is None else kind
    if kind == 0 and n:  # flip a byte
        data = bytearray(text.encode("utf-8", "surrogatepass"))
        pos = int(rng.integers(0, len(data)))
        data[pos] ^= 1 << int(rng.integers(0, 8))
        return data.decode("utf-8", "replace")
    if kind == 1:  # delete a span
        return text[:at] + text[at + int(rng.integers(1, 20)):]
    if kind == 2:  # duplicate a span
        span = text[at:at + int(rng.integers(1, 60))]
        return text[:at] + span * int(rng.integers(2, 6)) + text[at:]
    if kind == 3:  # unicode
        return text[:at] + str(rng.choice(_UNICODE)) + text[at:]
    if kind == 4:  # a long line
        piece = str(rng.choice(("A", "x", "P(x) ^ ", " v P(A)", "1", " ", "// ")))
        return text[:at] + piece * int(rng.integers(500, 5000)) + text[at:]
    if kind == 5:  # deep nesting
        opener = str(rng.choice(_NEST))
        depth = int(rng.integers(50, 1500))
        closer = ")" * depth if opener in ("(", "f(") else "]" * depth if opener == "[" else ""
        return text[:at] + opener * depth + "P(x)" + closer + text[at:]
    if kind == 6:  # a huge or odd number in place of a number, or anywhere
        number = str(rng.choice(_NUMBERS))
        digits = [i for i, c in enumerate(text) if c.isdigit()]
        if digits and rng.random() < 0.7:
            pos = int(rng.choice(digits))
            return text[:pos] + number + text[pos + 1:]
        return text[:at] + number + text[at:]
    if kind == 7:  # byte-order mark
        return "\ufeff" + text if rng.random() < 0.7 else text[:at] + "\ufeff" + text[at:]
    if kind == 8:  # CRLF / lone CR line ends
        return text.replace("\n", str(rng.choice(("\r\n", "\r", "\n\r"))))
    if kind == 9:  # NUL bytes
        return text[:at] + "\x00" * int(rng.integers(1, 4)) + text[at:]
    if kind == 10:  # splice from another seed
        start = int(rng.integers(0, len(other) + 1))
        return text[:at] + other[start:start + int(rng.integers(1, 200))] + text[at:]
    if kind == 11:  # an unterminated comment or string
        return text[:at] + str(rng.choice(("/*", "\"", "*/", "//", "#include \""))) + text[at:]
    if kind == 12:  # a big integer range
        lo = int(rng.integers(-5, 5))
        hi = int(10 ** rng.uniform(0, 5.5))
        return f"big = {{{lo}, ..., {hi}}}\nBig(big)\n1 Big(x)\n" + text
    if kind == 13:  # a chain of a binary connective
        op = str(rng.choice((" <=> ", " => ", " v ", " ^ ")))
        links = int(rng.integers(2, 40))
        return text + "\n1 " + op.join(["Smokes(x)"] * links) + "\n"
    # swap two lines
    lines = text.split("\n")
    if len(lines) > 1:
        i, j = (int(v) for v in rng.integers(0, len(lines), 2))
        lines[i], lines[j] = lines[j], lines[i]
    return "\n".join(lines)


def mutate(text: str, rng: np.random.Generator, other: str = "") -> str:
    """One to four random mutations of ``text``."""
    for _ in range(int(rng.integers(1, 5))):
        text = mutate_once(text, rng, other)
    return text


def check_texts(mln: str, db: str, learn: bool = False) -> None:
    """Read and compile one program and evidence text as ``hmlv check -e`` does."""
    from hmlv.ground._summary import summary
    from hmlv.ground.compile import compile_program
    from hmlv.lang.api import parse_db, parse_mln

    program = parse_mln(mln, "fuzz.mln")
    database = parse_db(db, "fuzz.db")
    result = compile_program(program, [database], mode="learn" if learn else "infer")
    summary(result.model, result.warnings, result.evidence)


class _Hung(Exception):
    """An input ran past the hard time-out."""


def _alarm(_signum, _frame):
    raise _Hung()


def run(n_inputs: int, seed, slow: float, shared: Path | None, save: Path | None,
        report_every: int = 10_000, label: str = "") -> tuple[int, int, int, float]:
    """Fuzz ``n_inputs`` inputs.

    Returns (non-HmlvError exceptions, inputs over ``slow`` s, located errors,
    slowest CPU seconds).
    """
    rng = np.random.default_rng(seed)
    seeds = _seeds(shared)
    crashes: dict[str, int] = {}
    n_crash = n_slow = n_error = 0
    worst = (0.0, None)
    signal.signal(signal.SIGALRM, _alarm)
    start = time.time()
    for i in range(n_inputs):
        mln, db = seeds[int(rng.integers(0, len(seeds)))]
        other_mln, other_db = seeds[int(rng.integers(0, len(seeds)))]
        which = rng.random()
        if which < 0.55:
            mln = mutate(mln, rng, other_mln)
        elif which < 0.9:
            db = mutate(db, rng, other_db)
        else:
            mln, db = mutate(mln, rng, other_mln), mutate(db, rng, other_db)
        learn = bool(rng.random() < 0.2)
        cpu = time.process_time()
        signal.alarm(int(max(20, 10 * slow)))
        try:
            check_texts(mln, db, learn)
        except HmlvError:
            n_error += 1
        except _Hung:
            n_slow += 1
            _keep(save, "hung", i, mln, db, "ran past the hard time-out")
        except Exception as error:  # noqa: BLE001 - counting them is the point
            n_crash += 1
            kind = f"{type(error).__name__}: {str(error)[:80]}"
            if kind not in crashes:
                print(f"input {i}: {kind}", file=sys.stderr)
                _keep(save, "crash", i, mln, db, traceback.format_exc())
            crashes[kind] = crashes.get(kind, 0) + 1
        finally:
            signal.alarm(0)
        spent = time.process_time() - cpu
        if spent > worst[0]:
            worst = (spent, i)
        if spent > slow:
            n_slow += 1
            print(f"input {i}: {spent:.2f} CPU s", file=sys.stderr)
            _keep(save, "slow", i, mln, db, f"{spent:.2f} CPU s")
        if report_every and (i + 1) % report_every == 0:
            print(f"{label}{i + 1} inputs: {n_crash} non-HmlvError exceptions, "
                  f"{n_slow} over {slow} s, {n_error} located errors, "
                  f"{time.time() - start:.0f} s", flush=True)
    print(f"{label}fuzzed {n_inputs} inputs ({len(seeds)} seeds): "
          f"{n_crash} non-HmlvError exceptions in {len(crashes)} kinds, "
          f"{n_slow} inputs over {slow} CPU s (slowest {worst[0]:.2f} s, input {worst[1]}), "
          f"{n_error} located errors; {time.time() - start:.0f} s wall", flush=True)
    return n_crash, n_slow, n_error, worst[0]


def _worker(job: tuple) -> tuple[int, int, int, float]:
    n_inputs, seed, slow, shared, save, index = job
    return run(n_inputs, seed, slow, shared, save, label=f"[job {index}] ")


def _keep(save: Path | None, kind: str, i: int, mln: str, db: str, note: str) -> None:
    if save is None:
        return
    save.mkdir(parents=True, exist_ok=True)
    for suffix, text in ((".mln", mln), (".db", db), (".txt", note)):
        (save / f"{kind}-{i}{suffix}").write_text(text, encoding="utf-8", errors="replace")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=100_000, help="inputs to try")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--slow", type=float, default=2.0, help="CPU seconds that count as slow")
    parser.add_argument("--shared", type=Path,
                        default=Path(__file__).resolve().parents[1] / ".." / "shared")
    parser.add_argument("--save", type=Path, default=None, help="write failing inputs here")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (inputs split)")
    args = parser.parse_args(argv)
    jobs = max(1, args.jobs)
    seeds = np.random.SeedSequence(args.seed).spawn(jobs)
    work = [(args.n // jobs + (i < args.n % jobs), seeds[i], args.slow, args.shared, args.save, i)
            for i in range(jobs)]
    if jobs == 1:
        results = [_worker(work[0])]
    else:
        import multiprocessing

        with multiprocessing.get_context("fork").Pool(jobs) as pool:
            results = pool.map(_worker, work)
    crashes = sum(r[0] for r in results)
    slow = sum(r[1] for r in results)
    errors = sum(r[2] for r in results)
    print(f"TOTAL: {args.n} inputs (seed {args.seed}, {jobs} jobs): {crashes} non-HmlvError "
          f"exceptions, {slow} inputs over {args.slow} CPU s (slowest "
          f"{max(r[3] for r in results):.2f} s), {errors} located errors")
    return 1 if crashes or slow else 0


if __name__ == "__main__":
    sys.exit(main())
