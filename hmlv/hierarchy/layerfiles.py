"""Write a layer's ground problem as ordinary Alchemy files (``--keep-layers``).

``layerN.mln`` holds the constants of every type, the layer's rule file as it
is, and the soft evidence as weighted ground unit formulas; ``layerN.db`` holds
the hard evidence (true spatial facts and closing false lines) and the candidate
query atoms as ``?`` lines.  ``hmlv infer -i layerN.mln -e layerN.db -q <queries>
-queryEvidence -bp`` on them gives the runner's marginals.  Files go through the
atomic writer (:mod:`hmlv._io`).
"""

from __future__ import annotations

from pathlib import Path

from hmlv._io import write_text
from hmlv.hierarchy.problem import LayerProblem

__all__ = ["mln_text", "db_text", "write_layer_files", "format_weight"]


def format_weight(weight: float) -> str:
    """A weight in a form Alchemy's scanner reads back to the same float."""
    text = repr(float(weight))
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text


def _atom(pred: str, args: tuple[str, ...]) -> str:
    return f"{pred}({', '.join(args)})" if args else pred


def mln_text(problem: LayerProblem, rules_text: str) -> str:
    """The layer's program: type constants, the rule file, soft evidence."""
    lines = [f"// {problem.layer.name}: constants of this image (written by hmlv detect)"]
    for type_name, names in problem.constants.items():
        lines.append(f"{type_name} = {{{', '.join(names)}}}")
    lines.append("")
    lines.append(f"// ---- {problem.layer.path.name} ----")
    lines.append(rules_text.rstrip("\n"))
    lines.append("")
    if problem.soft:
        lines.append("// soft evidence propagated from lower layers: weight = min-max "
                     "normalised probability")
        for pred, args, weight in problem.soft:
            lines.append(f"{format_weight(weight)} {_atom(pred, args)}")
    return "\n".join(lines) + "\n"


def db_text(problem: LayerProblem) -> str:
    """The layer's evidence: hard facts, closing false lines, and the query atoms as
    ``?`` lines (read with ``-queryEvidence``: the listed query atoms are the queries,
    every other grounding of a query predicate is false)."""
    lines = []
    for pred, tuples in problem.true_facts.items():
        lines.extend(_atom(pred, t) for t in tuples)
    for pred, tuples in problem.false_facts.items():
        lines.extend("!" + _atom(pred, t) for t in tuples)
    for pred, tuples in problem.candidates.items():
        lines.extend("?" + _atom(pred, t) for t in tuples)
    return "\n".join(lines) + "\n"


def write_layer_files(directory: Path, stem: str, problem: LayerProblem, rules_text: str,
                      marginals: dict[str, float] | None = None) -> tuple[Path, Path]:
    """Write ``<stem>.mln``, ``<stem>.db`` and ``<stem>.cmd`` (and the runner's marginals
    as ``<stem>.runner.result`` when given); return the ``.mln`` and ``.db`` paths."""
    directory.mkdir(parents=True, exist_ok=True)
    mln = directory / f"{stem}.mln"
    db = directory / f"{stem}.db"
    write_text(mln, mln_text(problem, rules_text))
    write_text(db, db_text(problem))
    queries = ",".join(problem.layer.queries)
    write_text(directory / f"{stem}.cmd",
                  f"hmlv infer -i {mln.name} -e {db.name} -r {stem}.result -q {queries}"
                  " -queryEvidence -bp\n")
    if marginals is not None:
        write_text(directory / f"{stem}.runner.result",
                      "".join(f"{atom} {p:.9g}\n" for atom, p in marginals.items()))
    return mln, db
