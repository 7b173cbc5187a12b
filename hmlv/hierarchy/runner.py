"""The multi-layer inference of the thesis (§3.2.2, Fig. 3.1): layer 1 ... layer N.

For each layer: build the layer's problem from the parts propagated so far
(:mod:`hmlv.hierarchy.problem`), run inference in-process
(:mod:`hmlv.hierarchy.engine`), apply the interface function
(:mod:`hmlv.hierarchy.interface`) and type-cast the kept atoms into new parts
for the next layers.  A part is identified by its kind and the set of layer-0
primitives under it: a kept atom over the same primitives as an earlier one of
the same kind (``cornerpair(C2,C1)`` after ``cornerpair(C1,C2)``, the two atoms
of one square) adds no new constant.  Object atoms that pass the threshold
become candidate detections for the final decision.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hmlv.errors import ConfigError
from hmlv.hierarchy.decision import Detection
from hmlv.hierarchy.engine import solve
from hmlv.hierarchy.interface import region_labels, select
from hmlv.hierarchy.layerfiles import write_layer_files
from hmlv.hierarchy.layermodel import LoadedModel
from hmlv.hierarchy.options import DetectOptions
from hmlv.hierarchy.parts import Part, compose_geometry, part_rows
from hmlv.hierarchy.problem import UNKNOWN, LayerProblem, build_problem
from hmlv.hierarchy.routines import RoutineEvaluator

__all__ = ["LayerReport", "HierarchyResult", "run_hierarchy", "primitive_parts"]


@dataclass(frozen=True)
class LayerReport:
    """What one layer did: sizes, marginals of its query atoms, kept atoms, seconds per stage."""

    layer: str
    n_constants: int
    n_candidates: int
    marginals: dict[str, float]
    kept: tuple[str, ...]
    timings: dict[str, float]


@dataclass(frozen=True)
class HierarchyResult:
    """One pass: candidate detections, propagated parts, and a report per layer."""

    candidates: list[Detection]
    parts: list[Part]
    layers: list[LayerReport]
    problems: list[LayerProblem] = field(default_factory=list)


def primitive_parts(model: LoadedModel, layer0) -> dict[str, list[Part]]:
    """Layer-0 constants as parts, by primitive kind of the manifest."""
    out: dict[str, list[Part]] = {}
    for kind in model.manifest.kinds.values():
        if kind.primitive:
            out[kind.name] = [Part(name, kind.name, geom, 1.0, (), frozenset([name]))
                              for name, geom in layer0.constants.items()
                              if geom.kind == kind.layer0]
    return out


def run_hierarchy(model: LoadedModel, layer0, tolerances, options: DetectOptions | None = None,
                  stem: str = "") -> HierarchyResult:
    """Run every layer of ``model`` on layer-0 evidence ``layer0`` (a vision ``Layer0``).

    Parameters
    ----------
    model : LoadedModel
    layer0 : hmlv.vision.evidence.Layer0
    tolerances : hmlv.vision.routines.tolerances.Tolerances
        Tolerances of the visual routines.
    options : DetectOptions, optional
        ``method``, ``seed`` (a fresh generator per pass) and ``keep_layers`` (write
        every layer's files there, and solve it from that text).
    stem : str
        File-name prefix of the kept layers (e.g. the image stem and pass).
    """
    options = options or DetectOptions()
    manifest = model.manifest
    rng = np.random.default_rng(options.seed)
    evaluator = RoutineEvaluator(tolerances)
    parts_by_kind = primitive_parts(model, layer0)
    counters: dict[str, int] = {}
    propagated: list[Part] = []
    candidates: list[Detection] = []
    reports: list[LayerReport] = []
    problems: list[LayerProblem] = []
    seen: set[tuple[str, frozenset]] = set()
    for layer in model.layers:
        spec = layer.spec
        t0 = time.perf_counter()
        problem = build_problem(manifest, spec, layer.info, parts_by_kind, evaluator)
        t1 = time.perf_counter()
        keep = options.keep_layers is not None
        marginals = (solve(layer, problem, options.method, rng, text=keep)
                     if problem.n_candidates else {})
        t2 = time.perf_counter()
        if keep:
            write_layer_files(Path(options.keep_layers), f"{stem}{spec.name}", problem,
                              layer.text, marginals)
        atoms = [(pred, args) for pred, tuples in problem.candidates.items() for args in tuples]
        # the engine's marginals are keyed and ordered as the candidate atoms
        probs = (np.fromiter(marginals.values(), dtype=np.float64, count=len(atoms))
                 if atoms else np.zeros(0))
        groups = np.array([a[0] for a in atoms], dtype=object) if atoms else None
        outputs = {o.predicate: o for o in spec.outputs}
        quality = atom_quality(problem, parts_by_kind, tolerances)
        rule = spec.interface or manifest.interface
        regions = atom_regions(problem, atoms, rule.region_cell) if rule.per_region else None
        keep = select(probs, rule, groups, regions=regions, quality=quality)
        score = rule.rank(probs, quality)
        kept_names = []
        # best ranked first, so that a duplicate keeps the best atom's probability
        for i in _kept_in_rank_order(keep, score, probs):
            (pred, args), p, q = atoms[i], probs[i], float(quality[i])
            kept_names.append(_text(pred, args))
            children = [problem.parts[a] for a in args]
            prims = frozenset().union(*(c.primitives for c in children))
            out = outputs[pred]
            if out.cast and (out.cast, prims) in seen:
                continue  # the same part again (e.g. the pair in the other order)
            if out.cast:
                seen.add((out.cast, prims))
                kind = manifest.kinds[out.cast]
                counters[kind.name] = counters.get(kind.name, 0) + 1
                geom = compose_geometry(kind.geometry, [c.geometry for c in children])
                part = Part(f"{kind.prefix}{counters[kind.name]}", kind.name, geom, float(p),
                            tuple(args), prims, pred, spec.index, q)
                parts_by_kind.setdefault(kind.name, []).append(part)
                propagated.append(part)
            obj = manifest.object_of(pred)
            if obj is not None:
                box = _union_box([c.extent for c in children])
                candidates.append(Detection(obj.label, box, float(p), tuple(args), prims,
                                            _text(pred, args), q, manifest.decision))
        t3 = time.perf_counter()
        reports.append(LayerReport(spec.name, sum(len(v) for v in problem.constants.values()),
                                   problem.n_candidates, marginals, tuple(kept_names),
                                   {"routines": t1 - t0, "inference": t2 - t1,
                                    "interface": t3 - t2}))
        problems.append(problem)
    return HierarchyResult(candidates, propagated, reports, problems)


def _kept_in_rank_order(keep: np.ndarray, score: np.ndarray, probs: np.ndarray) -> list[int]:
    """Indices of the kept atoms, best ranked first (by score, then probability; ties in
    atom order).

    The same list as stably sorting every atom and then dropping the unkept: the keys
    are totally ordered without NaN, so only the kept atoms need sorting.
    """
    score = np.asarray(score, dtype=np.float64)
    probs = np.asarray(probs, dtype=np.float64)
    if np.isnan(score).any() or np.isnan(probs).any():
        order = sorted(range(len(probs)), key=lambda i: (-score[i], -probs[i]))
        return [i for i in order if keep[i]]
    s, p = score.tolist(), probs.tolist()
    return sorted(np.flatnonzero(np.asarray(keep, dtype=bool)).tolist(),
                  key=lambda i: (-s[i], -p[i]))


def atom_quality(problem: LayerProblem, parts_by_kind: dict[str, list[Part]], tolerances
                 ) -> np.ndarray:
    """Quality in [0, 1] of every candidate atom of ``problem``, in candidate order.

    An output whose manifest entry names a ``quality`` score
    (:mod:`hmlv.vision.routines.quality`) is graded by it, on its arguments' geometry
    and the layer-0 primitives of the score's context kind; any other atom inherits
    the lowest quality of the parts it is made of (layer-0 primitives have 1).
    """
    from hmlv.vision.routines.quality import get_quality

    outputs = {o.predicate: o for o in problem.layer.outputs}
    graded = any(p.quality != 1.0 for p in problem.parts.values())
    out = []
    for pred, tuples in problem.candidates.items():
        spec = outputs[pred]
        if not tuples:
            continue
        if not spec.quality:
            if not graded:
                out.append(np.ones(len(tuples)))
                continue
            out.append(np.array([min((problem.parts[a].quality for a in args), default=1.0)
                                 for args in tuples], dtype=np.float64))
            continue
        score = get_quality(spec.quality)
        columns = [[problem.parts[args[k]] for args in tuples] for k in range(len(tuples[0]))]
        kinds = tuple(c[0].geometry.kind for c in columns)
        if kinds != score.arg_kinds:
            raise ConfigError(f"part quality '{spec.quality}' grades atoms over "
                              f"({', '.join(score.arg_kinds)}), not the "
                              f"({', '.join(kinds)}) of '{pred}'")
        context = [p for parts in parts_by_kind.values() for p in parts
                   if p.layer == 0 and p.geometry.kind == score.context]
        ctx = part_rows(context) if context else np.zeros((0, 4))
        out.append(np.clip(np.asarray(score.func([part_rows(c) for c in columns], ctx,
                                                 tolerances), dtype=np.float64), 0.0, 1.0))
    return np.concatenate(out) if out else np.zeros(0)


def atom_regions(problem: LayerProblem, atoms: list[tuple[str, tuple]], cell: float
                 ) -> np.ndarray:
    """Region label of every atom of ``atoms``: the ``cell``-pixel grid cell of its box
    centre.

    An atom's box is the bounding box of its arguments' boxes (each part's box is
    computed once, :attr:`~hmlv.hierarchy.parts.Part.box`).  For all the candidate
    atoms of the layer, in order (as the runner asks), the arguments are taken from the
    layer's evidence arrays.
    """
    evidence = problem.evidence
    names = evidence.constants
    corners = np.full((len(names), 4), np.nan)
    for code, name in enumerate(names):
        part = problem.parts.get(name)
        if part is not None:
            x, y, w, h = part.box
            corners[code] = (x, y, x + w, y + h)
    if len(atoms) == problem.n_candidates:
        groups = [codes for _, codes, truth in evidence.blocks if truth == UNKNOWN]
    else:
        code_of = {name: code for code, name in enumerate(names)}
        groups = [np.array([[code_of[a] for a in args]], dtype=np.int64) for _, args in atoms]
    boxes = [np.zeros((0, 4))]
    for codes in groups:
        c = corners[codes]                              # (atoms, arity, 4)
        lo = np.nanmin(c[:, :, :2], axis=1)
        hi = np.nanmax(c[:, :, 2:], axis=1)
        boxes.append(np.hstack([lo, hi - lo]))
    return region_labels(np.vstack(boxes), cell)


def _union_box(extents: list[tuple[float, float, float, float]]
               ) -> tuple[float, float, float, float]:
    """``(x, y, w, h)`` of the union of geometries with these extents (as
    :func:`~hmlv.hierarchy.parts.bbox_of` of their union)."""
    x0 = min(e[0] for e in extents)
    y0 = min(e[1] for e in extents)
    x1 = max(e[2] for e in extents)
    y1 = max(e[3] for e in extents)
    return (x0, y0, x1 - x0, y1 - y0)


def _text(pred: str, args) -> str:
    return f"{pred}({','.join(args)})"
