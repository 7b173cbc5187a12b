"""Turn a parsed :class:`~hmlv.lang.program.Program` and evidence into a CompiledModel.

Entry points:

* :func:`compile_program` -- model, evidence and warnings in one call (what the
  grounder and the CLI use);
* :func:`compile_model` -- the :class:`~hmlv.ground.model.CompiledModel` alone;
* :func:`build_evidence` -- the :class:`~hmlv.ground.model.Evidence` of a model.

Everything that does not depend on the evidence (declarations, typing, the
domains seen in the ``.mln`` text, the clauses of formulas without ``EXIST`` or
``+``) is computed once per program and cached on it, so compiling a small
model again with a fresh ``.db`` or fresh soft evidence costs little.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from hmlv.errors import (
    ArityError,
    ConfigError,
    HmlvError,
    InputError,
    SemanticError,
    SourceSpan,
    UnknownPredicateError,
    did_you_mean,
)
from hmlv.ground._typing import BUILTIN_FUNCTIONS, PREFIX_BUILTINS, Signature, type_formula
from hmlv.ground.cnf import builtin_rank, formula_clauses, has_exist, to_nnf
from hmlv.ground.domains import DomainTable, int_value
from hmlv.ground.model import (
    Clause,
    CompiledModel,
    Const,
    Evidence,
    FormulaInfo,
    Literal,
    Predicate,
    PredicateEvidence,
    Var,
)
from hmlv.lang import ast
from hmlv.lang.database import FALSE, TRUE, UNKNOWN, Database
from hmlv.lang.program import EvidenceInclude, Program
from hmlv.lang.writer import write_sentence

__all__ = ["Compiled", "compile_program", "compile_model", "build_evidence", "all_databases"]

_RESERVED_PREFIXES = ("isReturnValueOf", "funcVar", "SK_", "AlchemyPropositional")


@dataclass(frozen=True)
class Compiled:
    """What :func:`compile_program` returns: the model, its evidence, and warnings."""

    model: CompiledModel
    evidence: Evidence
    warnings: tuple[str, ...] = ()


@dataclass
class _Prepared:
    sig: Signature
    predicates: list[Predicate]
    pred_types: dict[str, tuple[str, ...]]  # every predicate evidence may name (incl. hidden)
    base: DomainTable
    formulas: list[tuple[ast.Formula, object]] = field(default_factory=list)
    errors: list[HmlvError] = field(default_factory=list)
    static: dict = field(default_factory=dict)


def _raise_collected(errors: list[HmlvError]) -> None:
    if errors:
        first = errors[0]
        first.errors = list(errors)  # every semantic error found, first one raised
        raise first


def _check_name(name: str, span, what: str) -> None:
    if name in PREFIX_BUILTINS or name in BUILTIN_FUNCTIONS:
        raise SemanticError(f"'{name}' is a built-in name and cannot be declared as a {what}", span)
    if name.startswith(_RESERVED_PREFIXES):
        raise SemanticError(f"'{name}' begins with a name Alchemy reserves", span)


def _prepare(program: Program) -> _Prepared:
    cached = program._cache.get("prepared")
    if cached is not None:
        return cached
    sig = Signature()
    prep = _Prepared(sig, [], {}, DomainTable())
    table = prep.base
    for statement in program.statements:
        try:
            if isinstance(statement, ast.TypeDecl):
                kind = "int" if statement.constants and statement.constants[0].is_int else "name"
                table.declare(
                    statement.name, [c.name for c in statement.constants], kind, statement.span
                )
                sig.types.add(statement.name)
            elif isinstance(statement, ast.PredicateDecl):
                _check_name(statement.name, statement.span, "predicate")
                if statement.name in sig.predicates:
                    raise SemanticError(
                        f"predicate '{statement.name}' is already declared", statement.span
                    )
                for type_name in statement.arg_types:
                    table.ensure(type_name, statement.span)
                    sig.types.add(type_name)
                sig.predicates[statement.name] = statement.arg_types
                prep.pred_types[statement.name] = statement.arg_types
                prep.predicates.append(
                    Predicate(statement.name, statement.arg_types, statement.unique, statement.span)
                )
            elif isinstance(statement, ast.FunctionDecl):
                _check_name(statement.name, statement.span, "function")
                if statement.name in sig.functions:
                    raise SemanticError(
                        f"function '{statement.name}' is already declared", statement.span
                    )
                for type_name in (statement.return_type, *statement.arg_types):
                    table.ensure(type_name, statement.span)
                    sig.types.add(type_name)
                sig.functions[statement.name] = (statement.return_type, statement.arg_types)
                types = (statement.return_type, *statement.arg_types)
                hidden = f"isReturnValueOf{statement.name}"
                prep.pred_types[hidden] = types
                prep.predicates.append(
                    Predicate(hidden, types, (False,) * len(types), statement.span, statement.name)
                )
            elif isinstance(statement, ast.Formula):
                typed = type_formula(statement, sig)
                for type_name, name, span in typed.constants:
                    table.add(type_name, name, span)
                prep.formulas.append((statement, typed))
            elif isinstance(statement, EvidenceInclude):
                _add_db_constants(table, statement.database, prep, sig)
        except InputError as error:
            prep.errors.append(error)
    program._cache["prepared"] = prep
    return prep


def _atom_span(db: Database, line: int, col: int, name: str) -> SourceSpan:
    return db.span(line, col, col + len(name) + (1 if db.lines and _signed(db, line, col) else 0))


def _signed(db: Database, line: int, col: int) -> bool:
    text = db.lines[line - 1] if line <= len(db.lines) else ""
    return col <= len(text) and text[col - 1] in "!?"


def _add_db_constants_fast(table: DomainTable, db: Database, prep: _Prepared) -> bool:
    """:func:`_add_db_constants` by whole columns; ``False`` (nothing done) when a line
    needs the general path's checks (functions, unknown predicate, wrong arity).

    New constants are added in order of first appearance in the file, as the
    general path adds them, and with the span of that first appearance.
    """
    if db.functions:
        return False
    columns = db.columns
    if columns is None:
        return False
    for name, pc in columns.predicates.items():
        types = prep.pred_types.get(name)
        if types is None or pc.arity != len(types):
            return False
    n_codes = len(columns.constants)
    width = max((pc.arity for pc in columns.predicates.values()), default=0) + 1
    never = np.iinfo(np.int64).max
    first_key: dict[str, np.ndarray] = {}  # type -> per constant code, min(atom*width + j)
    for name, pc in columns.predicates.items():
        for j, type_name in enumerate(prep.pred_types[name]):
            key = first_key.get(type_name)
            if key is None:
                key = first_key[type_name] = np.full(n_codes, never, dtype=np.int64)
            np.minimum.at(key, pc.args[:, j], pc.index * width + j)
    pending = []  # (first appearance key, type, constant)
    constants = columns.constants
    for type_name, key in first_key.items():
        lookup = table.lookup(type_name)
        present = np.flatnonzero(key != never)
        for code, first in zip(present.tolist(), key[present].tolist(), strict=True):
            constant = constants[code]
            if constant not in lookup:
                pending.append((first, type_name, constant))
    if not pending:
        return True
    pending.sort(key=lambda item: item[0])
    line_of = np.zeros(columns.n_atoms, dtype=np.int64)
    col_of = np.zeros(columns.n_atoms, dtype=np.int64)
    for pc in columns.predicates.values():
        line_of[pc.index] = pc.line
        col_of[pc.index] = pc.column
    atoms = [key // width for key, _, _ in pending]
    # the span only serves the error of a constant that does not fit a declared type
    declared = {t: table.declared_kind(t) is not None for t in first_key}
    add = table.add
    for line, col, (_key, type_name, constant) in zip(
            line_of[atoms].tolist(), col_of[atoms].tolist(), pending, strict=True):
        add(type_name, constant, db.span(line, col) if declared[type_name] else None)
    return True


def _add_db_constants(table: DomainTable, db: Database, prep: _Prepared, sig: Signature) -> None:
    if _add_db_constants_fast(table, db, prep):
        return
    pred_types = prep.pred_types
    add = table.add
    known: dict[str, tuple] = {}  # predicate -> (arg types, index dict of each type)
    for pred, args, _truth, line, col in db.atoms:
        entry = known.get(pred)
        if entry is None:
            types = pred_types.get(pred)
            if types is None:
                _db_atom_error(db, pred, args, line, col, types, pred_types)
            entry = known[pred] = (types, [table.lookup(t) for t in types])
        types, lookups = entry
        if len(types) != len(args):
            _db_atom_error(db, pred, args, line, col, types, pred_types)
        for arg, type_name, lookup in zip(args, types, lookups, strict=False):
            if arg not in lookup:
                add(type_name, arg, db.span(line, col))
    for func, value, args, line, col in db.functions:
        decl = sig.functions.get(func)
        if decl is None:
            hint = did_you_mean(func, sig.functions)
            raise UnknownPredicateError(f"unknown function '{func}'{hint}", db.span(line, col))
        if len(decl[1]) != len(args):
            raise ArityError(
                f"function '{func}' takes {len(decl[1])} argument(s), {len(args)} given",
                db.span(line, col),
            )
        for arg, type_name in zip((value, *args), (decl[0], *decl[1]), strict=False):
            add(type_name, arg, db.span(line, col))


def _db_atom_error(db, pred, args, line, col, types, pred_types):
    span = _atom_span(db, line, col, pred)
    if types is None:
        hint = did_you_mean(pred, pred_types)
        raise UnknownPredicateError(f"unknown predicate '{pred}'{hint}", span)
    raise ArityError(f"predicate '{pred}' takes {len(types)} argument(s), {len(args)} given", span)


def all_databases(program: Program, databases=()) -> tuple[Database, ...]:
    """The evidence a run reads: the program's included ``.db`` files, then ``databases``."""
    return (*program.databases, *databases)


# --- expansion of + and * on the AST -----------------------------------------


def _map_terms(node, fn):
    """Rebuild an AST sentence with every term passed through ``fn``.

    ``fn(term, bound)`` also gets the set of names bound by enclosing quantifiers.
    """
    return _map_terms_in(node, fn, frozenset())


def _map_terms_in(node, fn, bound):
    def mapped(term):
        return _map_term(term, lambda t: fn(t, bound))

    if isinstance(node, ast.Atom):
        return dataclasses.replace(node, args=tuple(mapped(a) for a in node.args))
    if isinstance(node, ast.Comparison):
        return dataclasses.replace(node, left=mapped(node.left), right=mapped(node.right))
    if isinstance(node, ast.Quantified):
        inner = bound | set(node.variables)
        return dataclasses.replace(node, body=_map_terms_in(node.body, fn, inner))
    if isinstance(node, (ast.Not, ast.Indivisible)):
        return dataclasses.replace(node, body=_map_terms_in(node.body, fn, bound))
    if isinstance(node, (ast.And, ast.Or)):
        return dataclasses.replace(
            node, items=tuple(_map_terms_in(i, fn, bound) for i in node.items)
        )
    return dataclasses.replace(
        node, left=_map_terms_in(node.left, fn, bound), right=_map_terms_in(node.right, fn, bound)
    )


def _map_term(term, fn):
    if isinstance(term, ast.FunctionTerm):
        return dataclasses.replace(term, args=tuple(_map_term(a, fn) for a in term.args))
    return fn(term)


def _star_copy(node, negate: list[bool], counter: list[int]):
    if isinstance(node, ast.Atom):
        if not node.star:
            return node
        k = counter[0]
        counter[0] += 1
        plain = dataclasses.replace(node, star=False)
        return ast.Not(plain, span=node.span) if negate[k] else plain
    if isinstance(node, ast.Comparison):
        return node
    if isinstance(node, (ast.Not, ast.Quantified, ast.Indivisible)):
        return dataclasses.replace(node, body=_star_copy(node.body, negate, counter))
    if isinstance(node, (ast.And, ast.Or)):
        return dataclasses.replace(
            node, items=tuple(_star_copy(i, negate, counter) for i in node.items)
        )
    left = _star_copy(node.left, negate, counter)
    return dataclasses.replace(node, left=left, right=_star_copy(node.right, negate, counter))


def _copies(formula: ast.Formula, typed, table: DomainTable):
    """The formula copies of ``+`` (per constant) then ``*`` (per sign) expansion."""
    sentences = [(formula.sentence, False)]
    if typed.plus_vars:
        domains = [table.constants(typed.var_types[v]) for v in typed.plus_vars]
        sentences = []
        for combo in itertools.product(*domains):
            mapping = dict(zip(typed.plus_vars, combo, strict=False))

            def fn(term, bound, mapping=mapping):
                # every free occurrence of a `+` variable, marked or not, takes the constant
                if (
                    isinstance(term, ast.Variable)
                    and term.name in mapping
                    and (term.name not in bound)
                ):
                    return ast.Constant(
                        mapping[term.name],
                        is_int=int_value(mapping[term.name]) is not None,
                        span=term.span,
                    )
                return term

            sentences.append((_map_terms(formula.sentence, fn), True))
    if typed.n_stars:
        starred = []
        for sentence, plus in sentences:
            for negate in itertools.product((True, False), repeat=typed.n_stars):
                starred.append((_star_copy(sentence, list(negate), [0]), plus))
        sentences = starred
    return sentences


# --- compilation -------------------------------------------------------------


class _ClauseSet:
    def __init__(self) -> None:
        self.index: dict[tuple, int] = {}
        self.rows: list[list] = []

    def add(self, literals, var_types, weight, hard, formula, flipped, learnable, prior,
            span: SourceSpan | None = None) -> None:
        key = (literals, var_types)
        at = self.index.get(key)
        if at is None:
            self.index[key] = len(self.rows)
            self.rows.append(
                [literals, var_types, weight, hard, [formula], flipped, learnable, prior]
            )
            return
        row = self.rows[at]
        row[2] += weight
        if not hard and not math.isfinite(row[2]):
            raise SemanticError(
                "the weights of this clause and an equal one add up past the largest finite "
                "number", span)
        row[3] = row[3] or hard
        if formula not in row[4]:
            row[4].append(formula)
        row[6] = row[6] and learnable
        row[7] += prior

    def clauses(self) -> tuple[Clause, ...]:
        out = []
        for literals, var_types, weight, hard, formulas, flipped, learnable, prior in self.rows:
            if hard:
                weight = 10.0
            out.append(
                Clause(
                    literals, var_types, weight, hard, tuple(formulas), flipped, learnable, prior
                )
            )
        return tuple(out)


def _pred_id_function(prep: _Prepared, extra: dict[str, int]):
    ids = {p.name: i for i, p in enumerate(prep.predicates)}
    base = len(ids)
    ids.update({name: base + i for i, name in enumerate(extra)})
    after = base + len(extra)

    def pred_id(name: str) -> int:
        found = ids.get(name)
        return found if found is not None else after + builtin_rank(name)

    return pred_id


def _formula_text(sentence, hard: bool) -> str:
    return write_sentence(sentence) + ("." if hard else "")


def compile_model(
    program: Program,
    databases=(),
    *,
    mode: str = "infer",
    prior_mean: float = 0.0,
    add_unit_clauses: bool = False,
    soft_evidence=(),
) -> CompiledModel:
    """Compile a program, with the constants of ``databases``, into a CompiledModel.

    Parameters
    ----------
    program : Program
        From :func:`hmlv.lang.api.load_mln` or :func:`~hmlv.lang.api.parse_mln`.
    databases : sequence of Database
        Evidence files (``-e``), in order; the program's own included ``.db``
        files are always used and need not be repeated.
    mode : {"infer", "learn"}
        ``infer``: a formula needs a weight or a period, and a flipped
        conjunction clause gets -w/n.  ``learn``: a formula without weight gets
        ``prior_mean``/n and flipped clauses keep +w/n.
    prior_mean : float
        Weight of unweighted formulas in ``learn`` mode.
    add_unit_clauses : bool
        Add ``P(a1,..)`` with weight ``prior_mean`` for every predicate that has
        no unit clause (learnwts' default).
    soft_evidence : sequence of (predicate, constants, weight)
        Weighted ground unit clauses added without text; new constants join the
        argument types.

    Returns
    -------
    CompiledModel

    Raises
    ------
    InputError
        A located error for the first problem found (the others are in its
        ``errors`` attribute when several semantic errors were found).
    """
    if mode not in ("infer", "learn"):
        raise ConfigError(f"mode must be 'infer' or 'learn', not {mode!r}")
    prep = _prepare(program)
    _raise_collected(prep.errors)
    table = prep.base.copy()
    for db in databases:
        _add_db_constants(table, db, prep, prep.sig)
    soft = []
    for pred, args, weight in soft_evidence:
        types = prep.pred_types.get(pred)
        if types is None:
            raise UnknownPredicateError(
                f"unknown predicate '{pred}' in soft evidence{did_you_mean(pred, prep.pred_types)}"
            )
        args = tuple(args)
        if len(types) != len(args):
            raise ArityError(
                f"predicate '{pred}' takes {len(types)} argument(s), "
                f"{len(args)} given in soft evidence"
            )
        soft.append(
            (
                pred,
                tuple(table.add(t, a) for t, a in zip(types, args, strict=False)),
                types,
                float(weight),
                args,
            )
        )
    try:
        table.check_nonempty()
    except SemanticError as error:
        if not databases and not program.databases:
            error.message += " (no evidence file was given)"
            error.args = (error.message,)
        raise

    builtin_preds: dict[str, tuple[str, str, tuple[str, ...]]] = {}
    for _formula, typed in prep.formulas:
        builtin_preds.update(typed.builtin_functions)
    pred_id = _pred_id_function(prep, builtin_preds)
    clause_set = _ClauseSet()
    infos: list[FormulaInfo] = []
    errors: list[HmlvError] = []
    key_base = (mode, float(prior_mean))
    for position, (formula, typed) in enumerate(prep.formulas):
        weight = formula.weight
        if weight is None and not formula.hard:
            if mode == "infer":
                errors.append(
                    SemanticError(
                        "a weight or full stop must be specified for: "
                        + write_sentence(formula.sentence),
                        formula.span,
                    )
                )
                continue
            weight = prior_mean
        static_key = (*key_base, position)
        produced = prep.static.get(static_key)
        if produced is None:
            produced = []
            for sentence, plus in _copies(formula, typed, table):
                copy_typed = (
                    typed
                    if sentence is formula.sentence
                    else type_formula(dataclasses.replace(formula, sentence=sentence), prep.sig)
                )
                clauses = formula_clauses(
                    copy_typed.tree,
                    copy_typed.var_types,
                    weight,
                    formula.hard,
                    mode,
                    constants_of=table.constants,
                    const_index=table.index,
                    pred_id=pred_id,
                    span=formula.span,
                )
                exist = has_exist(to_nnf(copy_typed.tree))
                text = _formula_text(sentence, formula.hard)
                produced.append((text, plus, exist, clauses))
            if not typed.plus_vars and not any(item[2] for item in produced):
                prep.static[static_key] = produced
        for text, plus, exist, clauses in produced:
            index = len(infos)
            flipped_any = any(c[3] for c in clauses)
            infos.append(
                FormulaInfo(
                    text,
                    formula.weight,
                    formula.hard,
                    formula.span,
                    has_exist=exist,
                    conjunction=mode == "learn" and flipped_any,
                    per_constant=plus,
                )
            )
            learnable = not formula.hard and not (formula.static and formula.weight)
            for literals, var_types, w, flipped in clauses:
                clause_set.add(literals, var_types, w, formula.hard, index, flipped, learnable, w,
                               formula.span)
    _raise_collected(errors)

    user_predicates = [p for p in prep.predicates if p.function is None]
    if add_unit_clauses:
        have_unit = set()
        for row in clause_set.rows:
            literals = row[0]
            if len(literals) == 1 and all(isinstance(a, Var) for a in literals[0].args):
                if len({a.index for a in literals[0].args}) == len(literals[0].args):
                    have_unit.add(literals[0].predicate)
        for pred in user_predicates:
            if pred.name in have_unit:
                continue
            args = tuple(Var(i) for i in range(pred.arity))
            literal = Literal(pred.name, True, args, pred.arg_types)
            text = pred.name + (
                "(" + ",".join(f"a{i + 1}" for i in range(pred.arity)) + ")" if pred.arity else ""
            )
            index = len(infos)
            infos.append(FormulaInfo(text, None, False, None))
            clause_set.add(
                (literal,),
                pred.arg_types,
                float(prior_mean),
                False,
                index,
                False,
                True,
                float(prior_mean),
            )

    for pred, indices, types, weight, names in soft:
        literal = Literal(pred, True, tuple(Const(i) for i in indices), types)
        text = pred + ("(" + ",".join(names) + ")" if names else "")
        index = len(infos)
        infos.append(FormulaInfo(text, weight, False, None))
        clause_set.add((literal,), (), weight, False, index, False, True, weight)

    predicates = list(prep.predicates)
    computed: dict[str, np.ndarray] = {}
    for name, (fname, ret, arg_types) in builtin_preds.items():
        types = (ret, *arg_types)
        predicates.append(Predicate(name, types, (False,) * len(types), None, fname))
        computed[name] = _compute_builtin(fname, ret, arg_types, table)
    return CompiledModel(
        types=table.freeze(),
        predicates=tuple(predicates),
        clauses=clause_set.clauses(),
        formulas=tuple(infos),
        mode=mode,
        computed=computed,
    )


def _c_div(a: int, b: int) -> int:
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


_NUMERIC = {
    "succ": lambda a: a + 1,
    "plus": lambda a, b: a + b,
    "minus": lambda a, b: a - b,
    "times": lambda a, b: a * b,
    "dividedBy": lambda a, b: None if b == 0 else _c_div(a, b),
    "mod": lambda a, b: None if b == 0 else a - b * _c_div(a, b),
}


def _concat(a: str, b: str) -> str:
    if a.startswith('"') and b.startswith('"'):
        return '"' + a[1:-1] + b[1:-1] + '"'
    return a + b


def _compute_builtin(fname: str, ret: str, arg_types, table: DomainTable) -> np.ndarray:
    """True tuples ``(value, arg1, ..)`` of a built-in function over the current domains."""
    ret_constants = table.constants(ret)
    rows = []
    arg_lists = [list(enumerate(table.constants(t))) for t in arg_types]
    if fname == "concat":
        lookup = {c: i for i, c in enumerate(ret_constants)}
        for combo in itertools.product(*arg_lists):
            found = lookup.get(_concat(*(c for _, c in combo)))
            if found is not None:
                rows.append((found, *(i for i, _ in combo)))
    else:
        lookup = {}
        for i, c in enumerate(ret_constants):
            value = int_value(c)
            if value is not None:
                lookup.setdefault(value, i)
        op = _NUMERIC[fname]
        for combo in itertools.product(*arg_lists):
            values = [int_value(c) for _, c in combo]
            if any(v is None for v in values):
                continue
            found = lookup.get(op(*values))
            if found is not None:
                rows.append((found, *(i for i, _ in combo)))
    return np.asarray(rows, dtype=np.int64).reshape(len(rows), 1 + len(arg_types))


def build_evidence(
    model: CompiledModel, databases, *, warnings: list[str] | None = None
) -> Evidence:
    """The :class:`Evidence` of ``databases`` (all of them: see :func:`all_databases`).

    A repeated atom keeps its last truth value (a message is appended to
    ``warnings`` when a list is given).  Two true atoms in one ``!`` block are an
    error located at the second.
    """
    databases = tuple(databases)
    fast = _evidence_fast(model, databases)
    if fast is not None:
        return fast
    types = model.types
    preds = {p.name: p for p in model.predicates}
    table: dict[str, dict[tuple[int, ...], list]] = {}
    known: dict[str, tuple] = {}  # predicate -> (its entries, index dict of each arg type)
    for db in databases:
        for pred, args, truth, line, col in db.atoms:
            entry = known.get(pred)
            if entry is None:
                predicate = preds.get(pred)
                if predicate is None:
                    _db_atom_error(db, pred, args, line, col, None, _arg_types(model))
                lookups = [types[t]._lookup() for t in predicate.arg_types]
                entry = known[pred] = (table.setdefault(pred, {}), lookups)
            entries, lookups = entry
            if len(lookups) != len(args):
                _db_atom_error(db, pred, args, line, col, preds[pred].arg_types, _arg_types(model))
            if len(args) == 1:
                key = (lookups[0][args[0]],)
            elif len(args) == 2:
                key = (lookups[0][args[0]], lookups[1][args[1]])
            else:
                key = tuple([lk[a] for lk, a in zip(lookups, args, strict=False)])
            if key in entries:
                _record(table, pred, key, truth, db, line, col, warnings, args)
            else:
                entries[key] = (truth, db, line, col)
        for func, value, args, line, col in db.functions:
            pred = f"isReturnValueOf{func}"
            predicate = preds[pred]
            key = tuple(
                types[t].index(a) for t, a in zip(predicate.arg_types, (value, *args), strict=False)
            )
            _record(table, pred, key, TRUE, db, line, col, warnings, (value, *args))
    out = {}
    for pred, entries in table.items():
        predicate = preds[pred]
        if predicate.has_block:
            _check_blocks(predicate, entries)
        arity = predicate.arity
        groups = {TRUE: [], FALSE: [], UNKNOWN: []}
        for key, entry in entries.items():
            groups[entry[0]].append(key)
        arrays = [
            np.asarray(groups[t], dtype=np.int64).reshape(len(groups[t]), arity)
            for t in (TRUE, FALSE, UNKNOWN)
        ]
        out[pred] = PredicateEvidence(*arrays)
    return Evidence(out)


def _evidence_fast(model: CompiledModel, databases) -> Evidence | None:
    """:func:`build_evidence` by whole columns, for the common case; ``None`` otherwise.

    Each file's atoms come grouped by predicate as arrays of constant codes
    (:attr:`~hmlv.lang.database.Database.columns`); each code is mapped to its
    constant index once per type, the rows are encoded as flat ids (numpy).
    Anything that needs a message or a per-atom rule -- function lines, an
    unknown predicate or constant, a wrong arity, a repeated atom, a ``!``
    block -- returns ``None`` and the general path handles it (with the same
    result, in the same order: file order, which is first appearance here).
    """
    preds = {p.name: p for p in model.predicates}
    parts: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for db in databases:
        columns = None if db.functions else db.columns
        if columns is None:
            return None
        tables: dict[str, np.ndarray] = {}  # type -> constant index of each file code
        for name, pc in columns.predicates.items():
            predicate = preds.get(name)
            if predicate is None or predicate.has_block or pc.arity != predicate.arity:
                return None
            keys = np.empty((len(pc.index), pc.arity), dtype=np.int64)
            for j, type_name in enumerate(predicate.arg_types):
                found = tables.get(type_name)
                if found is None:
                    lookup = model.types[type_name]._lookup()
                    found = tables[type_name] = np.fromiter(
                        (lookup.get(c, -1) for c in columns.constants), dtype=np.int64,
                        count=len(columns.constants))
                keys[:, j] = found[pc.args[:, j]]
            if (keys < 0).any():
                return None
            parts.setdefault(name, []).append((keys, pc.truth))
    out = {}
    for name, chunks in parts.items():
        predicate = preds[name]
        keys = chunks[0][0] if len(chunks) == 1 else np.concatenate([k for k, _ in chunks])
        truth = chunks[0][1] if len(chunks) == 1 else np.concatenate([t for _, t in chunks])
        n = len(keys)
        if predicate.arity == 0:
            if n > 1:
                return None
        else:
            shape = tuple(len(model.types[t].constants) for t in predicate.arg_types)
            try:
                flat = np.ravel_multi_index(tuple(keys.T), shape)
            except ValueError:  # more ground atoms than int64 counts
                return None
            if _has_repeats(flat, int(np.prod(shape, dtype=np.float64))):
                return None
        out[name] = PredicateEvidence(*(keys[truth == t] for t in (TRUE, FALSE, UNKNOWN)))
    return Evidence(out)


def _has_repeats(flat: np.ndarray, bound: float) -> bool:
    """Whether some value occurs twice in ``flat`` (values below ``bound``)."""
    if bound <= max(1 << 22, 16 * len(flat)):
        seen = np.zeros(int(bound), dtype=bool)
        seen[flat] = True
        return int(np.count_nonzero(seen)) != len(flat)
    ordered = np.sort(flat)
    return bool((ordered[1:] == ordered[:-1]).any())


_TRUTH_NAME = {TRUE: "TRUE", FALSE: "FALSE", UNKNOWN: "UNKNOWN"}


def _arg_types(model: CompiledModel) -> dict[str, tuple[str, ...]]:
    return {p.name: p.arg_types for p in model.predicates}


def _record(table, pred, key, truth, db, line, col, warnings, names) -> None:
    entries = table.setdefault(pred, {})
    old = entries.get(key)
    if old is not None and warnings is not None:
        text = pred + ("(" + ",".join(names) + ")" if names else "")
        warnings.append(
            f"{db.path}:{line}:{col}: duplicate ground atom {text}; "
            f"its truth value changed from {_TRUTH_NAME[old[0]]} to {_TRUTH_NAME[truth]}"
        )
    if old is not None:
        del entries[key]  # keep file order of the last occurrence
    entries[key] = (truth, db, line, col)


def _check_blocks(predicate: Predicate, entries) -> None:
    free = [i for i, u in enumerate(predicate.unique) if not u]
    seen: dict[tuple[int, ...], tuple] = {}
    for key, (truth, db, line, col) in entries.items():
        if truth != TRUE:
            continue
        block = tuple(key[i] for i in free)
        if block in seen:
            first = seen[block]
            raise SemanticError(
                f"more than one true atom in a block of mutually exclusive and exhaustive "
                f"'{predicate.name}' arguments (the first is at line {first[2]})",
                db.span(line, col),
            )
        seen[block] = (truth, db, line)


def compile_program(
    program: Program,
    databases=(),
    *,
    mode: str = "infer",
    prior_mean: float = 0.0,
    add_unit_clauses: bool = False,
    soft_evidence=(),
) -> Compiled:
    """Model, evidence (the program's included ``.db`` files, then ``databases``) and warnings.

    Parameters are those of :func:`compile_model`.
    """
    model = compile_model(
        program,
        databases,
        mode=mode,
        prior_mean=prior_mean,
        add_unit_clauses=add_unit_clauses,
        soft_evidence=soft_evidence,
    )
    warnings: list[str] = []
    evidence = build_evidence(model, all_databases(program, databases), warnings=warnings)
    return Compiled(model, evidence, tuple(warnings))
