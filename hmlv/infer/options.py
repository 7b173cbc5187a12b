"""Alchemy's ``infer`` flags mapped onto each algorithm's ``Options`` dataclass.

Alchemy accepts every flag with every method and ignores the ones a method does
not use; :func:`options_from_flags` does the same: a flag becomes an option of
the chosen method only when that method has the matching field.  Python callers
pass option names directly (:func:`build_options`), and there a misspelt name is
an error with a suggestion.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from types import ModuleType
from typing import Any

from hmlv.errors import ConfigError, did_you_mean

__all__ = ["FLAG_FIELDS", "METHOD_ALIASES", "canonical_method", "build_options",
           "options_from_flags"]

#: Alchemy flag (without the dash) -> candidate option field names, first match wins
FLAG_FIELDS: dict[str, tuple[str, ...]] = {
    "maxSteps": ("max_steps",),
    "mwsMaxSteps": ("max_steps", "mws_max_steps"),
    "tries": ("tries", "mws_tries"),
    "targetWt": ("target_weight", "target_wt"),
    "breakHardClauses": ("break_hard", "break_hard_clauses"),
    "heuristic": ("heuristic", "init_heuristic"),
    "tabuLength": ("tabu_length",),
    "burnMinSteps": ("burn_min_steps",),
    "burnMaxSteps": ("burn_max_steps", "burn_in"),
    "maxSeconds": ("max_seconds",),
    "numSolutions": ("num_solutions",),
    "saRatio": ("sa_ratio",),
    "saTemperature": ("sa_temperature",),
    "lateSa": ("late_sa",),
    "numChains": ("num_chains",),
    "convThresh": ("conv_thresh",),
    "convIterations": ("conv_iterations",),
    "damping": ("damping",),
}

#: ``-maxSteps`` is MC-SAT's / BP's sample count, never MaxWalkSAT's flips, which
#: come from ``-mwsMaxSteps``; for the other methods ``-mwsMaxSteps`` can only set
#: the flips of an inner MaxWalkSAT (MC-SAT's start), never their own ``max_steps``
_NOT_FOR_MAP = {"maxSteps"}
_INNER_MWS_FIELDS = {"mwsMaxSteps": ("mws_max_steps",)}

#: friendly names accepted by the Python API
METHOD_ALIASES = {"ms": "mcsat", "mc-sat": "mcsat", "map": "toulbar2", "mws": "maxwalksat",
                  "m": "toulbar2", "p": "gibbs"}


def canonical_method(name: str) -> str:
    """Registry name of a method given by its registry name or an alias (``"ms"``)."""
    return METHOD_ALIASES.get(name, name)


def build_options(module: ModuleType, method: str, options: Mapping[str, Any]):
    """``module.Options(**options)``, with a did-you-mean error for unknown names."""
    names = [f.name for f in dataclasses.fields(module.Options)]
    for key in options:
        if key not in names:
            raise ConfigError(f"unknown option '{key}' for method '{method}'"
                              f"{did_you_mean(key, names)}; its options are "
                              f"{', '.join(names)}")
    try:
        return module.Options(**options)
    except (TypeError, ValueError) as error:
        raise ConfigError(f"bad options for method '{method}': {error}") from None


def options_from_flags(module: ModuleType, method: str, flags: Mapping[str, Any]):
    """Options of ``method`` from Alchemy flag values (``{"maxSteps": 10000, ...}``).

    Flags whose value is ``None`` (not given) are left at the method's default;
    flags the method has no field for are ignored, as Alchemy ignores them.
    """
    names = {f.name for f in dataclasses.fields(module.Options)}
    chosen: dict[str, Any] = {}
    for flag, value in flags.items():
        if value is None:
            continue
        if method == "maxwalksat" and flag in _NOT_FOR_MAP:
            continue
        candidates = FLAG_FIELDS.get(flag, ())
        if method != "maxwalksat" and flag in _INNER_MWS_FIELDS:
            candidates = _INNER_MWS_FIELDS[flag]
        for field in candidates:
            if field in names:
                chosen[field] = value
                break
    return build_options(module, method, chosen)


# --- Alchemy's command-line flags (spec e.1, e.2) ---------------------------

#: flag -> kind: "str", "int", "float", or "tog" (a boolean that toggles)
INFER_FLAGS: dict[str, str] = {
    "i": "str", "e": "str", "r": "str", "q": "str", "f": "str", "cw": "str", "ow": "str",
    "seed": "int", "queryEvidence": "tog", "m": "tog", "a": "tog", "p": "tog", "ms": "tog",
    "bp": "tog", "exact": "tog", "mwsMaxSteps": "int", "tries": "int", "targetWt": "float",
    "breakHardClauses": "tog", "heuristic": "int", "tabuLength": "int",
    "burnMinSteps": "int", "burnMaxSteps": "int", "maxSteps": "int", "maxSeconds": "float",
    "numSolutions": "int", "saRatio": "int", "saTemperature": "int", "lateSa": "tog",
    "numChains": "int", "convThresh": "float", "convIterations": "int", "memLimit": "int",
    "-damping": "float", "-no-prune": "flag", "-quiet": "flag", "mws": "tog",
}

#: toggles whose default is on (giving the flag turns them off: U12)
_TOG_DEFAULT_ON = {"lateSa"}

_TRUE_WORDS = ("TRUE", "YES", "ON")
_FALSE_WORDS = ("FALSE", "NO", "OFF")


def _bool_word(word: str) -> bool | None:
    up = word.upper()
    if up == "1":
        return True
    if up == "0":
        return False
    if up and any(w.startswith(up) for w in _TRUE_WORDS) and up not in ("O",):
        return True
    if up and any(w.startswith(up) for w in _FALSE_WORDS):
        return False
    return None


def parse_alchemy_args(args: list[str], table: Mapping[str, str] = INFER_FLAGS
                       ) -> dict[str, Any]:
    """Parse Alchemy-style single-dash flags (exact names, tog flags toggle).

    Returns a dict from flag name (without the dash) to value; tog flags map
    to their final bool, flags not given are absent.

    Raises
    ------
    ConfigError
        For an unknown switch, a missing value or a value of the wrong kind.
    """
    out: dict[str, Any] = {}
    i = 0
    while i < len(args):
        word = args[i]
        if not word.startswith("-") or len(word) < 2:
            raise ConfigError(f"unexpected argument '{word}' (flags start with '-')")
        name = word[1:]
        kind = table.get(name)
        if kind is None:
            hint = did_you_mean(name, list(table)).replace("mean '", "mean '-")
            raise ConfigError(f"unknown switch: {word}{hint}")
        if kind == "flag":
            out[name] = True
            i += 1
            continue
        if kind == "tog":
            current = out.get(name, name in _TOG_DEFAULT_ON)
            if i + 1 < len(args) and not args[i + 1].startswith("-"):
                value = _bool_word(args[i + 1])
                if value is None:
                    raise ConfigError(f"boolean argument needed after {word}, got "
                                      f"'{args[i + 1]}'")
                out[name] = value
                i += 2
            else:
                out[name] = not current
                i += 1
            continue
        if i + 1 >= len(args):
            raise ConfigError(f"flag {word} needs a value")
        raw = args[i + 1]
        try:
            if kind == "int":
                value = int(raw)
            elif kind == "float":
                value = float(raw)
            else:
                value = raw
        except ValueError:
            raise ConfigError(f"flag {word} needs {'an integer' if kind == 'int' else 'a number'}"
                              f", got '{raw}'") from None
        out[name] = value
        i += 2
    return out


def choose_method(flags: Mapping[str, Any]) -> tuple[str, str]:
    """(registry method, output style) from the method flags, as Alchemy chooses (e.2).

    Output styles: ``"bp"``, ``"marginal"`` (smoothed), ``"exact"`` (raw, query
    order), ``"map"`` (``-m``), ``"map-all"`` (``-a``).
    """
    map_style = "map-all" if flags.get("a") and not flags.get("m") else "map"
    if flags.get("exact"):
        if flags.get("m") or flags.get("a"):
            return "exact", map_style
        return "exact", "exact"
    if flags.get("bp"):
        return "bp", "bp"
    if flags.get("m") or flags.get("a"):
        # exact MAP by toulbar2 unless -mws asks for Alchemy's MaxWalkSAT
        return ("maxwalksat" if flags.get("mws") else "toulbar2"), map_style
    if flags.get("ms"):
        return "mcsat", "marginal"
    if flags.get("p"):
        return "gibbs", "marginal"
    return "mcsat", "marginal"
