"""A vision model: the manifest (``manifest.json``) beside a model's layer ``.mln`` files.

The manifest is data: the layers in order, each layer's file, query predicates
and spatial evidence predicates (with the visual routine that computes each),
which output predicates are type-cast into which *kinds* of object part for the
next layers, which predicates are final object classes, and the parameters of
the interface function.  See ``mln_files/README.md`` for the schema.

:func:`load_manifest` reads and checks the JSON; :func:`load_model` also parses
every layer file and checks that each predicate the manifest names is declared
there with argument types the manifest can fill.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from hmlv.errors import ConfigError, ModelError, SourceSpan, did_you_mean
from hmlv.hierarchy.active import LOOKS
from hmlv.hierarchy.decision import DecisionRule
from hmlv.hierarchy.interface import InterfaceRule
from hmlv.vision.routines.quality import get_quality

__all__ = [
    "MANIFEST_NAME",
    "Kind",
    "EvidenceSpec",
    "OutputSpec",
    "LayerSpec",
    "ObjectSpec",
    "Manifest",
    "load_manifest",
    "default_model_dir",
    "resolve_model_dir",
    "bundled_models",
    "shadowing_folder",
]

#: file name of the manifest inside a model directory
MANIFEST_NAME = "manifest.json"


@dataclass(frozen=True)
class Kind:
    """A kind of object part: the typed constants one layer's output becomes.

    ``type`` is the Alchemy type of its constants in the layer files,
    ``predicate`` the unary predicate that holds for them (``isLine``,
    ``lstruct``), ``layer0`` the layer-0 geometry kind for primitives (their
    evidence is hard), ``prefix`` the constant-name prefix of composite parts
    (their evidence is soft), ``geometry`` the class name in
    :mod:`hmlv.vision.geometry` that builds a composite's geometry from its
    parts (empty: a plain union of the parts).
    """

    name: str
    type: str
    predicate: str
    layer0: str = ""
    prefix: str = ""
    geometry: str = ""

    @property
    def primitive(self) -> bool:
        return bool(self.layer0)


@dataclass(frozen=True)
class EvidenceSpec:
    """A spatial evidence predicate of a layer and the visual routine computing it."""

    predicate: str
    routine: str


@dataclass(frozen=True)
class OutputSpec:
    """A query predicate of a layer; ``cast`` names the kind it becomes (empty: none);
    ``quality`` names a part-quality score of :mod:`hmlv.vision.routines.quality` that
    grades its atoms (empty: the atoms inherit the lowest quality of their parts)."""

    predicate: str
    cast: str = ""
    quality: str = ""


@dataclass(frozen=True)
class LayerSpec:
    """One layer: its ``.mln`` file, input kinds, evidence and output predicates, and its own
    interface rule when the manifest overrides the model's for this layer."""

    index: int
    path: Path
    inputs: tuple[str, ...]
    evidence: tuple[EvidenceSpec, ...]
    outputs: tuple[OutputSpec, ...]
    interface: InterfaceRule | None = None

    @property
    def name(self) -> str:
        return f"layer{self.index}"

    @property
    def queries(self) -> tuple[str, ...]:
        return tuple(o.predicate for o in self.outputs)


@dataclass(frozen=True)
class ObjectSpec:
    """A final object class: its label and the query predicate that detects it."""

    label: str
    predicate: str


@dataclass(frozen=True)
class Manifest:
    """A whole vision model (see the module docstring)."""

    directory: Path
    name: str
    preset: str
    kinds: dict[str, Kind]
    layers: tuple[LayerSpec, ...]
    objects: tuple[ObjectSpec, ...]
    interface: InterfaceRule = field(default_factory=InterfaceRule)
    weight_bound: float = 16.0
    region_iou: float = 0.5
    roi_margin: float = 0.5
    roi_min: float = 48.0
    #: the looks active vision takes at each region unless the caller names them
    looks: tuple[str, ...] = ("relaxed",)
    description: str = ""
    decision: DecisionRule = field(default_factory=lambda: DecisionRule())

    def kind_of_type(self, type_name: str) -> Kind | None:
        """The kind whose constants have Alchemy type ``type_name`` (``None`` if none)."""
        for kind in self.kinds.values():
            if kind.type == type_name:
                return kind
        return None

    def object_of(self, predicate: str) -> ObjectSpec | None:
        """The object class detected by ``predicate`` (``None`` if it is no object)."""
        for obj in self.objects:
            if obj.predicate == predicate:
                return obj
        return None


def default_model_dir() -> Path:
    """The bundled ``mln_files`` directory (inside the package or beside it in a checkout)."""
    here = Path(__file__).resolve()
    for candidate in (here.parent.parent / "mln_files", here.parents[2] / "mln_files"):
        if candidate.is_dir():
            return candidate
    return here.parents[2] / "mln_files"


def bundled_models() -> list[str]:
    """Names of the bundled models (folders of ``mln_files`` with a manifest), sorted."""
    root = default_model_dir()
    if not root.is_dir():
        return []
    return sorted(p.name for p in root.iterdir() if (p / MANIFEST_NAME).is_file())


def _bare_name(model: str | Path) -> bool:
    """Whether ``model`` is a bare name (``icub``), not a path (``./icub``, ``a/icub``)."""
    if not isinstance(model, str):
        return False
    return bool(model) and "/" not in model and os.sep not in model and \
        not model.startswith(".") and not Path(model).is_absolute()


def resolve_model_dir(model: str | Path) -> Path:
    """A model directory as given, or a bundled model's name (``"synthetic"``).

    A bare name that is a bundled model's always means the bundled model, even when
    a folder of that name is in the working directory (:func:`shadowing_folder`
    tells the caller, who can name the folder as ``./icub``).
    """
    if _bare_name(model) and model in bundled_models():
        return default_model_dir() / model
    return Path(model)


def shadowing_folder(model: str | Path) -> Path | None:
    """The local folder that a bundled model's bare name would have meant, if any."""
    if _bare_name(model) and model in bundled_models() and Path(model).is_dir():
        return Path(model)
    return None


def _span(path: Path, text: str, needle: str) -> SourceSpan:
    """Location of the first occurrence of ``"needle"`` in the manifest text."""
    quoted = json.dumps(needle)
    for number, line in enumerate(text.splitlines(), start=1):
        col = line.find(quoted)
        if col >= 0:
            return SourceSpan(str(path), number, col + 1, col + 1 + len(quoted), line)
    return SourceSpan(str(path), 1, 1)


def _need(obj: dict, key: str, typ, where: str, path: Path, text: str):
    if key not in obj:
        raise ModelError(f"{where} has no '{key}' entry", _span(path, text, where.split()[-1]))
    value = obj[key]
    if not isinstance(value, typ):
        raise ModelError(f"'{key}' of {where} must be a {typ.__name__}", _span(path, text, key))
    return value


#: keys each manifest entry may have (a misspelt key is an error, not a silent default)
_KEYS = {
    "manifest": {"format", "name", "description", "preset", "interface", "soft_evidence",
                 "decision", "kinds", "layers", "objects"},
    "interface": {"factor", "min_probability", "scope", "max_parts", "tie", "region_cell",
                  "max_parts_per_region", "region_min_quality"},
    "soft_evidence": {"weight_bound"},
    "decision": {"region_iou", "roi_margin", "roi_min", "tie", "inside", "min_quality",
                 "inside_any_label", "resolution", "looks"},
    "kind": {"type", "predicate", "layer0", "prefix", "geometry"},
    "layer": {"file", "interface", "inputs", "evidence", "outputs"},
    "evidence": {"predicate", "routine"},
    "output": {"predicate", "cast", "quality"},
    "object": {"label", "predicate"},
}


def _check_keys(entry: dict, what: str, path: Path, text: str) -> None:
    """Raise :class:`ModelError` for a key of ``entry`` that a ``what`` entry cannot have."""
    allowed = _KEYS[what]
    for key in entry:
        if key not in allowed and not key.startswith("_"):
            raise ModelError(f"unknown key '{key}' in a {what} entry"
                             f"{did_you_mean(key, sorted(allowed))}", _span(path, text, key))


def _rule(entry: dict, base: InterfaceRule, path: Path, text: str) -> InterfaceRule:
    """An interface rule from a manifest entry, defaults from ``base``."""
    if not isinstance(entry, dict):
        raise ModelError("'interface' must be an object", _span(path, text, "interface"))
    _check_keys(entry, "interface", path, text)
    try:
        max_parts = entry.get("max_parts", base.max_parts)
        cell = entry.get("region_cell", base.region_cell)
        per_region = entry.get("max_parts_per_region", base.max_parts_per_region)
        return InterfaceRule(factor=float(entry.get("factor", base.factor)),
                             min_probability=float(entry.get("min_probability",
                                                             base.min_probability)),
                             scope=str(entry.get("scope", base.scope)),
                             max_parts=None if max_parts is None else int(max_parts),
                             tie=float(entry.get("tie", base.tie)),
                             region_cell=None if cell is None else float(cell),
                             max_parts_per_region=None if per_region is None
                             else int(per_region),
                             region_min_quality=float(entry.get("region_min_quality",
                                                                base.region_min_quality)))
    except (TypeError, ValueError) as error:
        message = getattr(error, "message", str(error))
        raise ModelError(f"bad interface entry: {message}", _span(path, text, "interface")
                         ) from None


def load_manifest(model: str | Path) -> Manifest:
    """Read and check ``manifest.json`` of a model directory (or a bundled model's name).

    Raises
    ------
    ModelError
        Missing directory or manifest, bad JSON, a missing layer file, an unknown
        kind, a cast or object naming an unknown predicate.
    """
    directory = resolve_model_dir(model)
    if not directory.is_dir():
        if _bare_name(model):
            names = bundled_models()
            raise ModelError(f"unknown model '{model}'{did_you_mean(str(model), names)}: "
                             f"no bundled model and no folder of that name; bundled models: "
                             f"{', '.join(names)} (or auto, or a model folder)")
        raise ModelError(f"model directory '{model}' does not exist")
    path = directory / MANIFEST_NAME
    if not path.is_file():
        raise ModelError(f"model directory '{directory}' has no {MANIFEST_NAME}")
    text = path.read_text(encoding="utf-8")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        lines = text.splitlines()
        line = lines[error.lineno - 1] if 0 < error.lineno <= len(lines) else None
        raise ModelError(f"manifest is not valid JSON: {error.msg}",
                         SourceSpan(str(path), error.lineno, error.colno, None, line)) from None
    if not isinstance(data, dict):
        raise ModelError("manifest must be a JSON object", SourceSpan(str(path), 1, 1))
    _check_keys(data, "manifest", path, text)

    kinds: dict[str, Kind] = {}
    for name, spec in _need(data, "kinds", dict, "manifest", path, text).items():
        if not isinstance(spec, dict):
            raise ModelError(f"kind '{name}' must be an object", _span(path, text, name))
        _check_keys(spec, "kind", path, text)
        kind = Kind(name=name,
                    type=_need(spec, "type", str, f"kind {name}", path, text),
                    predicate=_need(spec, "predicate", str, f"kind {name}", path, text),
                    layer0=str(spec.get("layer0", "")), prefix=str(spec.get("prefix", "")),
                    geometry=str(spec.get("geometry", "")))
        if not kind.primitive and not kind.prefix:
            raise ModelError(f"kind '{name}' needs either 'layer0' (a primitive) or 'prefix'",
                             _span(path, text, name))
        kinds[name] = kind

    rule = _rule(data.get("interface", {}), InterfaceRule(), path, text)
    layers = []
    produced: set[str] = {k.name for k in kinds.values() if k.primitive}
    raw_layers = _need(data, "layers", list, "manifest", path, text)
    if not raw_layers:
        raise ModelError("manifest lists no layers", _span(path, text, "layers"))
    for index, raw in enumerate(raw_layers, start=1):
        where = f"layer {index}"
        if not isinstance(raw, dict):
            raise ModelError(f"{where} must be an object", _span(path, text, "layers"))
        _check_keys(raw, "layer", path, text)
        file_name = _need(raw, "file", str, where, path, text)
        layer_path = directory / file_name
        if not layer_path.is_file():
            raise ModelError(f"layer file '{file_name}' does not exist in '{directory}'",
                             _span(path, text, file_name))
        inputs = tuple(_need(raw, "inputs", list, where, path, text))
        for kind in inputs:
            if kind not in kinds:
                raise ModelError(f"{where} takes unknown kind '{kind}'{did_you_mean(kind, kinds)}",
                                 _span(path, text, kind))
            if kind not in produced:
                raise ModelError(f"{where} takes kind '{kind}', which no earlier layer produces",
                                 _span(path, text, kind))
        evidence = []
        for item in raw.get("evidence", []):
            pred = _need(item, "predicate", str, f"evidence of {where}", path, text)
            _check_keys(item, "evidence", path, text)
            evidence.append(EvidenceSpec(pred, str(item.get("routine", pred))))
        outputs = []
        for item in _need(raw, "outputs", list, where, path, text):
            pred = _need(item, "predicate", str, f"output of {where}", path, text)
            _check_keys(item, "output", path, text)
            cast = str(item.get("cast", ""))
            if cast and cast not in kinds:
                raise ModelError(f"output '{pred}' is cast to unknown kind '{cast}'"
                                 f"{did_you_mean(cast, kinds)}", _span(path, text, cast))
            quality = str(item.get("quality", ""))
            if quality:
                try:
                    get_quality(quality)
                except ConfigError as error:
                    raise ModelError(f"output '{pred}' names an {error.message}",
                                     _span(path, text, quality)) from None
            outputs.append(OutputSpec(pred, cast, quality))
        if not outputs:
            raise ModelError(f"{where} has no output predicates", _span(path, text, file_name))
        produced.update(o.cast for o in outputs if o.cast)
        own = _rule(raw["interface"], rule, path, text) if "interface" in raw else None
        layers.append(LayerSpec(index, layer_path, inputs, tuple(evidence), tuple(outputs), own))

    all_outputs = {o.predicate for layer in layers for o in layer.outputs}
    objects = []
    for item in _need(data, "objects", list, "manifest", path, text):
        label = _need(item, "label", str, "object", path, text)
        _check_keys(item, "object", path, text)
        pred = _need(item, "predicate", str, f"object {label}", path, text)
        if pred not in all_outputs:
            raise ModelError(f"object '{label}' names '{pred}', which is no layer's output"
                             f"{did_you_mean(pred, all_outputs)}", _span(path, text, pred))
        objects.append(ObjectSpec(label, pred))

    soft = data.get("soft_evidence", {})
    decision = data.get("decision", {})

    def _flag(value, key: str) -> bool:
        if not isinstance(value, bool):
            raise ModelError(f"decision {key} must be true or false, not {value!r}",
                             _span(path, text, key))
        return value

    for what, entry in (("soft_evidence", soft), ("decision", decision)):
        if not isinstance(entry, dict):
            raise ModelError(f"'{what}' must be an object", _span(path, text, what))
        _check_keys(entry, what, path, text)
    try:
        rule_of_decision = DecisionRule(
            tie=float(decision.get("tie", 0.0)),
            inside=None if decision.get("inside") is None else float(decision["inside"]),
            min_quality=float(decision.get("min_quality", 0.0)),
            inside_any_label=_flag(decision.get("inside_any_label", False),
                                   "inside_any_label"),
            resolution=float(decision.get("resolution", 0.0)))
    except (TypeError, ValueError) as error:
        message = getattr(error, "message", str(error))
        raise ModelError(f"bad decision entry: {message}", _span(path, text, "decision")
                         ) from None
    looks = decision.get("looks", ["relaxed"])
    if (not isinstance(looks, list) or not looks
            or any(not isinstance(v, str) or v not in LOOKS for v in looks)):
        raise ModelError(f"decision looks must be a list of {', '.join(LOOKS)}, not {looks!r}",
                         _span(path, text, "looks"))
    return Manifest(
        directory=directory, name=str(data.get("name", directory.name)),
        preset=str(data.get("preset", directory.name)), kinds=kinds, layers=tuple(layers),
        objects=tuple(objects), interface=rule,
        weight_bound=float(soft.get("weight_bound", 16.0)),
        region_iou=float(decision.get("region_iou", 0.5)),
        roi_margin=float(decision.get("roi_margin", 0.5)),
        roi_min=float(decision.get("roi_min", 48.0)),
        looks=tuple(looks),
        description=str(data.get("description", "")),
        decision=rule_of_decision,
    )
