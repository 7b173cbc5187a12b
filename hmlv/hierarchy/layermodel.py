"""Parse a model's layer files and check them against its manifest.

:func:`load_layer` parses one layer ``.mln`` (with the language front end) and
reads off what the runner needs (:class:`~hmlv.hierarchy.problem.LayerModelInfo`):
declared predicates and, for each query predicate, the bodies of the rules that
conclude it (``body => query``), which tell which hard evidence a candidate
tuple needs.  :func:`load_model` does this for every layer and checks that every
predicate the manifest names is declared with types the manifest can fill.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hmlv.errors import ModelError, SourceSpan, did_you_mean
from hmlv.hierarchy.manifest import LayerSpec, Manifest, load_manifest
from hmlv.hierarchy.problem import LayerModelInfo
from hmlv.hierarchy.routines import check_routine
from hmlv.lang import ast

__all__ = ["LoadedLayer", "LoadedModel", "load_layer", "load_model", "model_info"]


@dataclass(frozen=True)
class LoadedLayer:
    """A layer: its manifest entry, parsed program, rule text and :class:`LayerModelInfo`."""

    spec: LayerSpec
    program: object
    text: str
    info: LayerModelInfo


@dataclass(frozen=True)
class LoadedModel:
    """A manifest with every layer parsed and checked."""

    manifest: Manifest
    layers: tuple[LoadedLayer, ...]


def _atoms_of_conjunction(sentence) -> list[ast.Atom] | None:
    """The atoms of ``A ^ B ^ ...`` (all positive), or ``None`` for anything else."""
    if isinstance(sentence, ast.Atom):
        return [sentence]
    if isinstance(sentence, ast.And):
        out = []
        for item in sentence.items:
            if not isinstance(item, ast.Atom):
                return None
            out.append(item)
        return out
    return None


def _mentions(sentence, predicate: str, positive: bool = True) -> bool:
    """Whether ``predicate`` occurs in ``sentence`` with the given polarity."""
    if isinstance(sentence, ast.Atom):
        return positive and sentence.predicate == predicate
    if isinstance(sentence, ast.Not):
        return _mentions(sentence.body, predicate, not positive)
    if isinstance(sentence, (ast.And, ast.Or)):
        return any(_mentions(s, predicate, positive) for s in sentence.items)
    if isinstance(sentence, ast.Implies):
        return (_mentions(sentence.left, predicate, not positive)
                or _mentions(sentence.right, predicate, positive))
    if isinstance(sentence, ast.Equiv):
        return True if (_mentions(sentence.left, predicate, True)
                        or _mentions(sentence.right, predicate, True)
                        or _mentions(sentence.left, predicate, False)
                        or _mentions(sentence.right, predicate, False)) else False
    if isinstance(sentence, (ast.Quantified, ast.Indivisible)):
        return _mentions(sentence.body, predicate, positive)
    return False


def _body_requirements(head: ast.Atom, body: list[ast.Atom]) -> list[tuple[str, tuple[int, ...]]]:
    """``(predicate, positions)`` for each body atom over variables of the head."""
    head_vars = [a.name if isinstance(a, ast.Variable) else None for a in head.args]
    out = []
    for atom in body:
        positions = []
        for arg in atom.args:
            if not isinstance(arg, ast.Variable) or arg.name not in head_vars:
                break
            positions.append(head_vars.index(arg.name))
        else:
            out.append((atom.predicate, tuple(positions)))
    return out


def model_info(program, queries: tuple[str, ...]) -> LayerModelInfo:
    """Declarations and rule bodies of a parsed layer program (see :class:`LayerModelInfo`)."""
    declarations = {d.name: tuple(d.arg_types) for d in program.predicates}
    bodies: dict[str, list | None] = {q: [] for q in queries}
    for formula in program.formulas:
        sentence = formula.sentence
        for q in queries:
            if bodies[q] is None or not _mentions(sentence, q, True):
                continue
            rules = []
            if isinstance(sentence, ast.Implies):
                rules.append((sentence.left, sentence.right))
            elif isinstance(sentence, ast.Equiv):
                rules += [(sentence.left, sentence.right), (sentence.right, sentence.left)]
            elif (isinstance(sentence, ast.Atom) and formula.weight is not None
                  and formula.weight < 0):
                continue  # a negative prior only pushes the query down
            else:
                bodies[q] = None
                continue
            readable = True
            for left, right in rules:
                if not _mentions(right, q, True):
                    continue
                if not isinstance(right, ast.Atom) or right.predicate != q:
                    readable = False
                    break
                atoms = _atoms_of_conjunction(left)
                if atoms is None:
                    readable = False
                    break
                bodies[q].append(_body_requirements(right, atoms))
            if not readable:
                bodies[q] = None
    projections, uncovered = _projections(program.formulas, set(queries))
    return LayerModelInfo(declarations=declarations, bodies=bodies, projections=projections,
                          uncovered=frozenset(uncovered))


def _atoms(sentence) -> list[ast.Atom]:
    """Every atom of a sentence."""
    if isinstance(sentence, ast.Atom):
        return [sentence]
    if isinstance(sentence, ast.Not):
        return _atoms(sentence.body)
    if isinstance(sentence, (ast.And, ast.Or)):
        return [a for item in sentence.items for a in _atoms(item)]
    if isinstance(sentence, (ast.Implies, ast.Equiv)):
        return _atoms(sentence.left) + _atoms(sentence.right)
    if isinstance(sentence, (ast.Quantified, ast.Indivisible)):
        return _atoms(sentence.body)
    return []


def _projections(formulas, queries: set[str]):
    """Where each non-query atom of a formula takes its arguments from the formula's query atom.

    Returns ``(projections, uncovered)``: ``projections[P]`` lists ``(Q, positions)``
    for every atom ``P(...)`` whose arguments are variables of the formula's single
    query atom ``Q(...)`` (``positions`` indexes Q's arguments); predicates with any
    other occurrence are in ``uncovered``.
    """
    projections: dict[str, set] = {}
    uncovered: set[str] = set()
    for formula in formulas:
        atoms = _atoms(formula.sentence)
        heads = [a for a in atoms if a.predicate in queries]
        head_vars = None
        if len({(h.predicate, h.args) for h in heads}) == 1:
            head = heads[0]
            names = [a.name if isinstance(a, ast.Variable) else None for a in head.args]
            if None not in names and len(set(names)) == len(names):
                head_vars = names
        for atom in atoms:
            if atom.predicate in queries:
                continue
            positions = []
            if head_vars is not None:
                for arg in atom.args:
                    if not isinstance(arg, ast.Variable) or arg.name not in head_vars:
                        break
                    positions.append(head_vars.index(arg.name))
                else:
                    projections.setdefault(atom.predicate, set()).add(
                        (heads[0].predicate, tuple(positions)))
                    continue
            uncovered.add(atom.predicate)
    return {p: sorted(v) for p, v in projections.items()}, uncovered


def _parse(path: Path):
    """Parse one ``.mln`` file with the language front end."""
    try:
        from hmlv.lang.api import load_mln
    except ImportError:  # pragma: no cover - the front end's loader not yet in place
        from hmlv.lang.program import build_program

        text = path.read_text(encoding="utf-8")
        return build_program(text, str(path), real_path=path)
    return load_mln(str(path))


def _decl_span(layer: LayerSpec, text: str, name: str) -> SourceSpan:
    for number, line in enumerate(text.splitlines(), start=1):
        col = line.find(name)
        if col >= 0:
            return SourceSpan(str(layer.path), number, col + 1, col + 1 + len(name), line)
    return SourceSpan(str(layer.path), 1, 1)


def load_layer(manifest: Manifest, layer: LayerSpec) -> LoadedLayer:
    """Parse one layer file and check the manifest's names against its declarations."""
    text = layer.path.read_text(encoding="utf-8")
    program = _parse(layer.path)
    info = model_info(program, layer.queries)
    decl = info.declarations
    where = f"{manifest.directory / 'manifest.json'}"

    def need(name: str, role: str) -> tuple[str, ...]:
        if name not in decl:
            raise ModelError(f"manifest names {role} '{name}', which {layer.path.name} does not "
                             f"declare{did_you_mean(name, decl)}", SourceSpan(where, 1, 1))
        return decl[name]

    input_types = {}
    for kind_name in layer.inputs:
        kind = manifest.kinds[kind_name]
        types = need(kind.predicate, f"the predicate of kind '{kind_name}'")
        if types != (kind.type,):
            raise ModelError(f"{layer.path.name} declares {kind.predicate}"
                             f"({', '.join(types)}), but kind '{kind_name}' has type "
                             f"'{kind.type}'", _decl_span(layer, text, kind.predicate))
        input_types[kind.type] = kind_name
    for spec in layer.evidence:
        types = need(spec.predicate, "evidence predicate")
        check_routine(spec.routine)
        for t in types:
            if t not in input_types:
                raise ModelError(f"evidence predicate {spec.predicate} of {layer.path.name} "
                                 f"takes type '{t}', which none of the layer's input kinds has",
                                 _decl_span(layer, text, spec.predicate))
    for out in layer.outputs:
        types = need(out.predicate, "query predicate")
        for t in types:
            if t not in input_types:
                raise ModelError(f"query predicate {out.predicate} of {layer.path.name} takes "
                                 f"type '{t}', which none of the layer's input kinds has",
                                 _decl_span(layer, text, out.predicate))
    return LoadedLayer(spec=layer, program=program, text=text, info=info)


_CACHE: dict[tuple, LoadedModel] = {}


def load_model(model) -> LoadedModel:
    """Load a model directory (or bundled model name): manifest plus parsed, checked layers.

    Parsed models are cached by directory and file modification times.
    """
    manifest = load_manifest(model)
    key = (str(manifest.directory.resolve()),) + tuple(
        (str(layer.path), layer.path.stat().st_mtime_ns) for layer in manifest.layers) + (
        (manifest.directory / "manifest.json").stat().st_mtime_ns,)
    cached = _CACHE.get(key)
    if cached is not None:
        return cached
    loaded = LoadedModel(manifest, tuple(load_layer(manifest, layer)
                                         for layer in manifest.layers))
    _CACHE[key] = loaded
    return loaded
