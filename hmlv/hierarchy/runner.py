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
from hmlv.hierarchy.parts import Part, UnionGeometry, bbox_of, compose_geometry
from hmlv.hierarchy.problem import LayerProblem, build_problem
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
        probs = np.array([marginals.get(_text(pred, args), 0.0) for pred, args in atoms])
        groups = np.array([a[0] for a in atoms], dtype=object) if atoms else None
        outputs = {o.predicate: o for o in spec.outputs}
        quality = atom_quality(problem, parts_by_kind, tolerances)
        rule = spec.interface or manifest.interface
        regions = atom_regions(problem, atoms, rule.region_cell) if rule.per_region else None
        keep = select(probs, rule, groups, regions=regions, quality=quality)
        score = rule.rank(probs, quality)
        kept_names = []
        # best ranked first, so that a duplicate keeps the best atom's probability
        order = sorted(range(len(atoms)), key=lambda i: (-score[i], -probs[i]))
        for i in order:
            (pred, args), p, q = atoms[i], probs[i], float(quality[i])
            if not keep[i]:
                continue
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
                box = bbox_of(UnionGeometry(tuple(c.geometry for c in children)))
                candidates.append(Detection(obj.label, box, float(p), tuple(args), prims,
                                            _text(pred, args), q, manifest.decision))
        t3 = time.perf_counter()
        reports.append(LayerReport(spec.name, sum(len(v) for v in problem.constants.values()),
                                   problem.n_candidates, marginals, tuple(kept_names),
                                   {"routines": t1 - t0, "inference": t2 - t1,
                                    "interface": t3 - t2}))
        problems.append(problem)
    return HierarchyResult(candidates, propagated, reports, problems)


def atom_quality(problem: LayerProblem, parts_by_kind: dict[str, list[Part]], tolerances
                 ) -> np.ndarray:
    """Quality in [0, 1] of every candidate atom of ``problem``, in candidate order.

    An output whose manifest entry names a ``quality`` score
    (:mod:`hmlv.vision.routines.quality`) is graded by it, on its arguments' geometry
    and the layer-0 primitives of the score's context kind; any other atom inherits
    the lowest quality of the parts it is made of (layer-0 primitives have 1).
    """
    from hmlv.vision.routines import as_array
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
        columns = [[problem.parts[args[k]].geometry for args in tuples]
                   for k in range(len(tuples[0]))]
        kinds = tuple(c[0].kind for c in columns)
        if kinds != score.arg_kinds:
            raise ConfigError(f"part quality '{spec.quality}' grades atoms over "
                              f"({', '.join(score.arg_kinds)}), not the "
                              f"({', '.join(kinds)}) of '{pred}'")
        context = [p.geometry for parts in parts_by_kind.values() for p in parts
                   if p.layer == 0 and p.geometry.kind == score.context]
        ctx = as_array(context) if context else np.zeros((0, 4))
        out.append(np.clip(np.asarray(score.func([as_array(c) for c in columns], ctx,
                                                 tolerances), dtype=np.float64), 0.0, 1.0))
    return np.concatenate(out) if out else np.zeros(0)


def atom_regions(problem: LayerProblem, atoms: list[tuple[str, tuple]], cell: float
                 ) -> np.ndarray:
    """Region label of every candidate atom: the ``cell``-pixel grid cell of its box centre.

    An atom's box is the bounding box of its arguments' boxes (each part's box is
    computed once).
    """
    boxes: dict[str, np.ndarray] = {}

    def corners(name: str) -> np.ndarray:
        if name not in boxes:
            x, y, w, h = bbox_of(problem.parts[name].geometry)
            boxes[name] = np.array([x, y, x + w, y + h])
        return boxes[name]

    out = np.zeros((len(atoms), 4))
    for i, (_, args) in enumerate(atoms):
        c = np.array([corners(a) for a in args]).reshape(-1, 4)
        lo, hi = c[:, :2].min(axis=0), c[:, 2:].max(axis=0)
        out[i] = (lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1])
    return region_labels(out, cell)


def _text(pred: str, args) -> str:
    return f"{pred}({','.join(args)})"
