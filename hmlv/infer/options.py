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
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from hmlv.errors import ConfigError, did_you_mean

__all__ = ["FLAG_FIELDS", "METHOD_ALIASES", "canonical_method", "build_options",
           "options_from_flags", "Flag", "flag_table", "INFER_TABLE", "INFER_FLAGS",
           "flags_help", "unused_notes", "parse_alchemy_args", "choose_method"]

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
    "samplesPerTest": ("samples_per_test",),
    "testConvergence": ("test_convergence",),
    "minSteps": ("min_steps",),
    "delta": ("delta",),
    "epsilonError": ("epsilon_error",),
    "fracConverged": ("frac_converged",),
    "lncIter": ("max_rounds",),
    "walksatType": ("init",),
}

#: flags whose value is translated for its field: ``-walksatType 1`` is a MaxWalkSAT start
_TRANSLATE = {"walksatType": lambda value: "maxwalksat" if value else "walksat"}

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
                chosen[field] = _TRANSLATE[flag](value) if flag in _TRANSLATE else value
                break
    return build_options(module, method, chosen)


# --- Alchemy's command-line flags ---------------------------------------------


@dataclass(frozen=True)
class Flag:
    """One row of a command's flag table (its parser, its ``--help`` line, its note).

    Attributes
    ----------
    name : str
        The flag without its leading dash, as Alchemy spells it (``"maxSteps"``);
        hmlv's own long flags keep their second dash (``"-damping"``).
    kind : str
        ``"str"``, ``"int"``, ``"float"``, ``"tog"`` (a boolean that toggles, or
        takes ``true``/``false``) or ``"flag"`` (a switch without a value).
    help : str
        One line for ``--help``.
    unused : str
        Empty when hmlv acts on the flag; otherwise why it changes nothing in
        hmlv (the command says so on stderr when the flag is given).
    """

    name: str
    kind: str
    help: str
    unused: str = ""


def flag_table(*rows: Flag) -> dict[str, Flag]:
    """A flag table: ``{name: Flag}`` in the order given (rows are easy to add)."""
    return {row.name: row for row in rows}


_LAZY = "hmlv grounds the whole network at once (in flat arrays, pruned to the query)"
_HYPERCUBE = "hypercube lifting: hmlv lifts by colour passing on the ground network (-lifted)"
_TEMPERING = "for simulated tempering (-simtp), which hmlv replaces by Gibbs sampling"
_HYBRID = "for hybrid MLNs (continuous variables), which hmlv's language does not have"
#: ``hmlv infer``'s flags: Alchemy's (its usage text) and hmlv's own (two dashes)
INFER_TABLE: dict[str, Flag] = flag_table(
    Flag("i", "str", "comma-separated input .mln files"),
    Flag("e", "str", "comma-separated evidence .db files"),
    Flag("r", "str", "the result file to write"),
    Flag("q", "str", "query predicates or atoms, comma-separated (Smokes,Cancer(Anna))"),
    Flag("f", "str", "a .db file of ground query atoms"),
    Flag("cw", "str", "closed-world predicates (unknown atoms false), comma-separated"),
    Flag("ow", "str", "open-world evidence predicates, comma-separated"),
    Flag("queryEvidence", "tog", "query atoms not in the evidence are false evidence"),
    Flag("m", "tog", "MAP inference (exact, by toulbar2): print the true query atoms"),
    Flag("a", "tog", "MAP inference: print every query atom with 0/1"),
    Flag("mws", "tog", "with -m/-a: Alchemy's MaxWalkSAT instead of toulbar2's exact search"),
    Flag("p", "tog", "Gibbs sampling"),
    Flag("ms", "tog", "MC-SAT (the default method)"),
    Flag("bp", "tog", "loopy belief propagation"),
    Flag("lifted", "tog", "lifted BP (colour passing, counting BP): BP's marginals, faster on "
         "symmetric networks"),
    Flag("exact", "tog", "exact enumeration (small networks; with -m/-a: exact MAP)"),
    Flag("efbp", "tog", "expanding-frontier BP: hmlv runs full BP, which it approximates"),
    Flag("decision", "tog", "decision inference", "hmlv has no utility formulas or action atoms; "
         "the chosen method runs"),
    Flag("simtp", "tog", "simulated tempering: hmlv runs Gibbs sampling (-p) instead"),
    Flag("outputNetwork", "tog", "write the ground network to -r instead of running inference"),
    Flag("counts", "tog", "clause counts instead of atom values", "hmlv writes atom values; "
         "clause counts of a database come from 'hmlv learnwts'"),
    Flag("seed", "int", "random seed (default 2350877, as Alchemy)"),
    Flag("lazy", "tog", "lazy inference", _LAZY),
    Flag("lazyNoApprox", "tog", "lazy inference without approximation", _LAZY),
    Flag("memLimit", "int", "refuse a grounding predicted to need more than this many KB "
         "(default 4 GiB; -1: no limit)"),
    Flag("PrintSamplePerIteration", "tog", "print HMCS samples", _HYBRID),
    Flag("SAInterval", "int", "hybrid SA interval", _HYBRID),
    Flag("MaxSeconds", "str", "hybrid MaxWalkSAT / SA seconds", _HYBRID),
    Flag("SATempDownRatio", "float", "hybrid SA temperature ratio", _HYBRID),
    Flag("SA", "tog", "hybrid simulated annealing", _HYBRID),
    Flag("hybrid", "tog", "hybrid MLN inference", _HYBRID),
    Flag("propstdev", "str", "hybrid proposal deviation", _HYBRID),
    Flag("contSamples", "str", "hybrid continuous samples file", _HYBRID),
    Flag("mwsMaxSteps", "int", "MaxWalkSAT flips (100000; MC-SAT's start too)"),
    Flag("tries", "int", "MaxWalkSAT restarts (1)"),
    Flag("targetWt", "float", "MaxWalkSAT stops at this unsatisfied weight"),
    Flag("breakHardClauses", "tog", "MaxWalkSAT may break a hard clause"),
    Flag("heuristic", "int", "MaxWalkSAT move: 0 random, 1 best, 2 tabu (default), 3 SampleSAT"),
    Flag("tabuLength", "int", "MaxWalkSAT tabu length"),
    Flag("lazyLowState", "tog", "MaxWalkSAT's way of saving its best state", "hmlv keeps the "
         "best state in one array; the answer is the same"),
    Flag("burnMinSteps", "int", "MCMC: fewest burn-in steps"),
    Flag("burnMaxSteps", "int", "MCMC: burn-in steps (100)"),
    Flag("minSteps", "int", "Gibbs: fewest samples per chain before -testConvergence may stop "
         "it"),
    Flag("maxSteps", "int", "MCMC samples / BP iterations (1000)"),
    Flag("maxSeconds", "float", "MC-SAT: stop sampling after this many seconds; -m/-a: "
         "toulbar2's time limit (60)"),
    Flag("subInterval", "int", "tempering swap interval", _TEMPERING),
    Flag("numRuns", "int", "tempering runs", _TEMPERING),
    Flag("numSwap", "int", "tempering swapping chains", _TEMPERING),
    Flag("useHC", "tog", "hypercube lifted representation", _HYPERCUBE),
    Flag("useCT", "tog", "hypercube constraints", _HYPERCUBE),
    Flag("explicitRep", "tog", "explicit lifted representation", _HYPERCUBE),
    Flag("hcCreateType", "str", "hypercube creation method", _HYPERCUBE),
    Flag("hcCreateNoise", "float", "hypercube creation noise", _HYPERCUBE),
    Flag("lncIter", "int", "lifted network construction iterations (0: until stable); hmlv's "
         "colour passing rounds"),
    Flag("noHC", "str", "predicates without hypercubes", _HYPERCUBE),
    Flag("convThresh", "float", "BP: largest belief change counted as converged (1e-4)"),
    Flag("convIterations", "int", "BP: converged iterations in a row needed (20)"),
    Flag("numSolutions", "int", "MC-SAT: SampleSAT returns the n-th solution"),
    Flag("saRatio", "int", "MC-SAT: percent of simulated-annealing moves in SampleSAT"),
    Flag("saTemperature", "int", "MC-SAT: SampleSAT's annealing temperature (/100)"),
    Flag("lateSa", "tog", "MC-SAT: annealing only once a solution is found (on; toggles off)"),
    Flag("numChains", "int", "Gibbs: chains (10)"),
    Flag("delta", "float", "Gibbs: allowed probability of exceeding -epsilonError (0.05)"),
    Flag("epsilonError", "float", "Gibbs: fractional error of a converged probability (0.01)"),
    Flag("fracConverged", "float", "Gibbs: fraction of atoms that must converge (0.95)"),
    Flag("walksatType", "int", "Gibbs start: 1 MaxWalkSAT (default), 0 random"),
    Flag("testConvergence", "tog", "Gibbs: a chain stops once -fracConverged of its atoms "
         "have converged"),
    Flag("samplesPerTest", "int", "Gibbs: samples between convergence tests (100)"),
    Flag("-damping", "float", "hmlv: BP damping in [0, 1) (0, Alchemy's, means none)"),
    Flag("-no-prune", "flag", "hmlv: keep the whole network (no query-relevant pruning)"),
    Flag("-quiet", "flag", "hmlv: no progress bar"),
)

#: flag -> kind of every ``infer`` flag (the parser's view of :data:`INFER_TABLE`)
INFER_FLAGS: dict[str, str] = {name: row.kind for name, row in INFER_TABLE.items()}

_KIND_WORDS = {"str": "<string>", "int": "<integer>", "float": "<number>", "tog": "[bool]",
               "flag": ""}


def flags_help(table: Mapping[str, Flag]) -> str:
    """One line per flag of ``table``: ``-name <kind>  help`` (for ``--help``)."""
    heads = {name: f"-{name} {_KIND_WORDS[row.kind]}".rstrip() for name, row in table.items()}
    width = max(len(h) for h in heads.values()) + 2
    lines = []
    for name, row in table.items():
        text = row.help + (f" [no effect in hmlv: {row.unused}]" if row.unused else "")
        lines.append(f"  {heads[name]:<{width}}{text}")
    return "\n".join(lines)


def unused_notes(given: Mapping[str, Any], table: Mapping[str, Flag]) -> list[str]:
    """One note per given flag that changes nothing in hmlv: ``-lazy: why``."""
    return [f"-{name}: accepted, no effect: {table[name].unused}" for name in given
            if name in table and table[name].unused]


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


def parse_alchemy_args(args: list[str], table: Mapping[str, str | Flag] = INFER_FLAGS
                       ) -> dict[str, Any]:
    """Parse Alchemy-style single-dash flags (exact names, tog flags toggle).

    ``table`` maps each flag to its kind, or is a table of :class:`Flag` rows.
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
        if isinstance(kind, Flag):
            kind = kind.kind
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
    """(registry method, output style) from the method flags, as Alchemy chooses.

    Output styles: ``"bp"``, ``"marginal"`` (smoothed), ``"exact"`` (raw, query
    order), ``"map"`` (``-m``), ``"map-all"`` (``-a``).  ``-lifted`` lifts BP
    (``-bp``, ``-efbp``, or no other method); ``-efbp`` runs BP, ``-simtp`` Gibbs.
    """
    map_style = "map-all" if flags.get("a") and not flags.get("m") else "map"
    bp_name = "lifted_bp" if flags.get("lifted") else "bp"
    if flags.get("exact"):
        if flags.get("m") or flags.get("a"):
            return "exact", map_style
        return "exact", "exact"
    if flags.get("bp") or flags.get("efbp"):
        return bp_name, "bp"
    if flags.get("m") or flags.get("a"):
        # exact MAP by toulbar2 unless -mws asks for Alchemy's MaxWalkSAT
        return ("maxwalksat" if flags.get("mws") else "toulbar2"), map_style
    if flags.get("ms"):
        return "mcsat", "marginal"
    if flags.get("p") or flags.get("simtp"):
        return "gibbs", "marginal"
    if flags.get("lifted"):
        return "lifted_bp", "bp"
    return "mcsat", "marginal"


def method_notes(flags: Mapping[str, Any], method: str) -> list[str]:
    """Notes on method flags that hmlv reads differently from Alchemy (for stderr)."""
    notes = []
    if flags.get("lifted") and method != "lifted_bp":
        notes.append(f"-lifted: hmlv lifts BP only; {method} runs on the ground network")
    if flags.get("efbp") and method in ("bp", "lifted_bp"):
        notes.append("-efbp: hmlv runs full BP (expanding-frontier BP approximates it)")
    if flags.get("simtp") and method == "gibbs":
        notes.append("-simtp: hmlv has no simulated tempering; Gibbs sampling runs instead")
    return notes
