"""Hand a :class:`~hmlv.infer._cost_network.CostNetwork` to toulbar2 and read its answer.

Two ways in: the ``pytoulbar2`` module (in-process, from PyPI) and the
``toulbar2`` program (Debian's package), given the network in its native
``.wcsp`` format, whose integer costs are exactly the network's (its UAI reader
would turn probabilities back into costs at its own precision).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass

import numpy as np

from hmlv.infer._cost_network import CostNetwork

__all__ = ["SolverAnswer", "solve_module", "solve_binary", "have_module", "binary_path",
           "wcsp_lines"]


@dataclass(frozen=True)
class SolverAnswer:
    """What toulbar2 returned: a state (None: none found), its cost and the best bound.

    Costs are in the network's integer units; ``optimal`` means the search ended
    (the cost is the optimum), ``lower_bound`` is the proven bound either way.
    """

    state: np.ndarray | None
    cost: int | None
    lower_bound: int
    optimal: bool
    solver: str


def have_module() -> bool:
    """Whether ``pytoulbar2`` can be imported (without importing it)."""
    import importlib.util

    return importlib.util.find_spec("pytoulbar2") is not None


def binary_path() -> str | None:
    """Path of the ``toulbar2`` program, or None."""
    return shutil.which("toulbar2")


def _time_limit(seconds: float) -> int:
    return max(1, int(math.ceil(seconds)))


def solve_module(cn: CostNetwork, seconds: float, seed: int) -> SolverAnswer:
    """Solve with ``pytoulbar2`` within ``seconds`` of CPU time."""
    import pytoulbar2

    cfn = pytoulbar2.CFN(ubinit=cn.top, resolution=0, seed=seed, verbose=-1)
    if cn.n_vars:
        cfn.AddVariables(cn.n_vars, "x", 0, 1)
    for k, (scopes, costs) in cn.tables.items():
        if not scopes.shape[0]:
            continue
        shaped = costs.astype(np.float64).reshape((-1,) + (2,) * k)
        cfn.AddFunctions(np.ascontiguousarray(scopes[:, 0] if k == 1 else scopes), shaped)
    wcsp = cfn.CFN.wcsp
    for f in cn.nary:
        index = wcsp.postNaryConstraintBegin(list(f.scope), int(f.default), len(f.tuples))
        for values, cost in zip(f.tuples, f.costs, strict=True):
            wcsp.postNaryConstraintTuple(index, list(values), int(cost))
        wcsp.postNaryConstraintEnd(index)
    if cn.n_vars == 0:
        return SolverAnswer(np.zeros(0, dtype=np.int8), 0, 0, True, "pytoulbar2")
    answer = cfn.Solve(timeLimit=_time_limit(seconds))
    bound = int(round(cfn.GetDDualBound()))
    if answer is None:
        return SolverAnswer(None, None, bound, False, "pytoulbar2")
    values, cost, _ = answer
    cost = int(round(cost))
    return SolverAnswer(np.asarray(values, dtype=np.int8), cost, min(bound, cost),
                        bound >= cost, "pytoulbar2")


def wcsp_lines(cn: CostNetwork, name: str = "hmlv") -> list[str]:
    """The network in toulbar2's ``.wcsp`` text format (integer costs, upper bound ``top``)."""
    body: list[str] = []
    count = 0
    for k, (scopes, costs) in cn.tables.items():
        for scope, row in zip(scopes.tolist(), costs.tolist(), strict=True):
            listed = [(i, c) for i, c in enumerate(row) if c]
            body.append(f"{k} {' '.join(map(str, scope))} 0 {len(listed)}")
            for i, c in listed:
                bits = [(i >> (k - 1 - j)) & 1 for j in range(k)]
                body.append(f"{' '.join(map(str, bits))} {c}")
            count += 1
    for f in cn.nary:
        body.append(f"{len(f.scope)} {' '.join(map(str, f.scope))} {f.default} {len(f.tuples)}")
        body.extend(f"{' '.join(map(str, t))} {c}" for t, c in
                    zip(f.tuples, f.costs, strict=True))
        count += 1
    head = [f"{name} {cn.n_vars} 2 {count} {cn.top}", " ".join(["2"] * cn.n_vars)]
    return head + body


_NEW = re.compile(r"^New solution: (\d+)")
_OPT = re.compile(r"^Optimum: (\d+)")
_BOUNDS = re.compile(r"\[(\d+), *(\d+)\]")


def solve_binary(cn: CostNetwork, seconds: float, seed: int, program: str) -> SolverAnswer:
    """Solve with the ``toulbar2`` program within ``seconds`` of CPU time."""
    if cn.n_vars == 0:
        return SolverAnswer(np.zeros(0, dtype=np.int8), 0, 0, True, "toulbar2")
    with tempfile.TemporaryDirectory(prefix="hmlv-tb2-") as folder:
        path = os.path.join(folder, "net.wcsp")
        with open(path, "w") as handle:
            handle.write("\n".join(wcsp_lines(cn)) + "\n")
        try:
            run = subprocess.run([program, path, "-s", f"-timer={_time_limit(seconds)}",
                                  f"-seed={seed}"], capture_output=True, text=True,
                                 timeout=_time_limit(seconds) * 3 + 30)
        except (OSError, subprocess.TimeoutExpired):
            return SolverAnswer(None, None, 0, False, "toulbar2")
    lines = run.stdout.splitlines()
    state, cost, bound, optimal = None, None, 0, False
    for i, line in enumerate(lines):
        found = _NEW.match(line)
        if found and i + 1 < len(lines):
            cost = int(found.group(1))
            state = np.array(lines[i + 1].split(), dtype=np.int8)
        opt = _OPT.match(line)
        if opt:
            optimal = True
            bound = int(opt.group(1))
        for low, _ in _BOUNDS.findall(line):
            bound = max(bound, int(low))
    if state is not None and state.shape[0] != cn.n_vars:
        state, cost = None, None
    if cost is not None:
        bound = min(bound, cost)
    return SolverAnswer(state, cost, bound, optimal and state is not None, "toulbar2")
