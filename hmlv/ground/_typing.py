"""Type inference for one formula and its translation into the internal logic tree.

The tree is made of tuples, read by :mod:`hmlv.ground.cnf`:

* ``("lit", pred, positive, args, types, star)`` with ``args`` a tuple of
  ``("v", name)`` / ``("c", name)``, ``types`` the type of each argument, and
  ``star`` the index of a ``*`` atom (or ``-1``);
* ``("not", t)``, ``("and", [t..])``, ``("or", [t..])``, ``("imp", a, b)``,
  ``("eqv", a, b)``, ``("exist", names, t)``, ``("forall", names, t)``.

Quantified variables are renamed ``name#k`` (a fresh scope).  Function
terms are removed here (quirk Q8, done right): ``F[f(x)]`` becomes
``FORALL v (!isReturnValueOf<f>(v, x) v F[v])`` at formula level, or
``EXIST v (isReturnValueOf<f>(v, x) ^ F[v])`` inside the ``EXIST`` that binds x.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hmlv.errors import (
    ArgumentTypeError,
    ArityError,
    SemanticError,
    SourceSpan,
    UnknownPredicateError,
    did_you_mean,
)
from hmlv.lang import ast

__all__ = [
    "PREFIX_BUILTINS",
    "BUILTIN_FUNCTIONS",
    "Signature",
    "TypedFormula",
    "type_formula",
]

#: prefix spellings of the internal predicates (language reference §4), matched by exact name (Q7)
PREFIX_BUILTINS = {
    "greaterThan": ">",
    "lessThan": "<",
    "greaterThanEq": ">=",
    "lessThanEq": "<=",
    "substr": "substr",
}
#: built-in functions and their arity
BUILTIN_FUNCTIONS = {
    "succ": 1,
    "plus": 2,
    "minus": 2,
    "times": 2,
    "dividedBy": 2,
    "mod": 2,
    "concat": 2,
}


@dataclass
class Signature:
    """Declared predicates (name -> arg types) and functions (name -> (ret, arg types))."""

    predicates: dict[str, tuple[str, ...]] = field(default_factory=dict)
    functions: dict[str, tuple[str, tuple[str, ...]]] = field(default_factory=dict)
    types: set[str] = field(default_factory=set)


@dataclass
class TypedFormula:
    """A formula after typing: the tree, variable types, and what expansion needs."""

    tree: tuple
    var_types: dict[str, str]
    plus_vars: list[str]
    n_stars: int
    constants: list[tuple[str, str, SourceSpan | None]]
    builtin_functions: dict[str, tuple[str, str, tuple[str, ...]]]


class _Typer:
    def __init__(self, sig: Signature, span: SourceSpan | None) -> None:
        self.sig = sig
        self.span = span
        self.parent: dict[object, object] = {}
        self.root_type: dict[object, tuple[str, SourceSpan | None]] = {}
        self.scopes: list[tuple[int, dict[str, str]]] = []
        self.scope_count = 0
        self.rename_count = 0
        self.fresh_count = 0
        self.func_count = 0
        self.lifted: dict[int, list] = {}
        self.func_cache: dict[tuple, tuple] = {}
        self.var_spans: dict[str, SourceSpan | None] = {}
        self.plus_vars: list[str] = []
        self.n_stars = 0
        self.const_nodes: list[tuple[object, str, SourceSpan | None]] = []
        self.builtin_nodes: list[tuple[str, str, object, tuple]] = []

    # -- union-find over type variables
    def find(self, node):
        parent = self.parent.setdefault(node, node)
        if parent is node or parent == node:
            return node
        root = self.find(parent)
        self.parent[node] = root
        return root

    def set_type(self, node, type_name: str, span, what: str) -> None:
        root = self.find(node)
        known = self.root_type.get(root)
        if known is None:
            self.root_type[root] = (type_name, span)
        elif known[0] != type_name:
            raise ArgumentTypeError(
                f"{what} has type '{type_name}' here "
                f"but type '{known[0]}' elsewhere in the formula",
                span,
            )

    def unify(self, a, b, span, what: str) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return
        ta, tb = self.root_type.get(ra), self.root_type.get(rb)
        if ta is not None and tb is not None and ta[0] != tb[0]:
            raise ArgumentTypeError(f"{what} compares type '{ta[0]}' with type '{tb[0]}'", span)
        self.parent[ra] = rb
        if tb is None and ta is not None:
            self.root_type[rb] = ta

    def fresh(self):
        self.fresh_count += 1
        return ("n", self.fresh_count)

    # -- terms
    def lookup_var(self, name: str) -> str:
        for _, scope in reversed(self.scopes):
            if name in scope:
                return scope[name]
        return name

    def term(self, t):
        if isinstance(t, ast.Variable):
            if t.name in self.sig.types:
                raise SemanticError(
                    f"'{t.name}' is a type name and cannot be used as a variable", t.span
                )
            internal = self.lookup_var(t.name)
            if t.plus:
                if internal != t.name:
                    raise SemanticError(
                        f"'+' cannot be applied to the quantified variable '{t.name}'", t.span
                    )
                if internal not in self.plus_vars:
                    self.plus_vars.append(internal)
            self.var_spans.setdefault(internal, t.span)
            return ("v", internal), ("v", internal), t.span
        if isinstance(t, ast.Constant):
            node = self.fresh()
            self.const_nodes.append((node, t.name, t.span))
            return ("c", t.name), node, t.span
        return self.function_term(t)

    def function_term(self, t: ast.FunctionTerm):
        name = t.name
        user = self.sig.functions.get(name)
        if user is None and name not in BUILTIN_FUNCTIONS:
            hint = did_you_mean(name, [*self.sig.functions, *BUILTIN_FUNCTIONS])
            raise UnknownPredicateError(f"unknown function '{name}'{hint}", t.span)
        arity = len(user[1]) if user is not None else BUILTIN_FUNCTIONS[name]
        if len(t.args) != arity:
            raise ArityError(
                f"function '{name}' takes {arity} argument(s), {len(t.args)} given", t.span
            )
        args = [self.term(a) for a in t.args]
        refs = tuple(a[0] for a in args)
        scope = self.lift_scope(refs)
        key = (name, refs, scope)
        if key in self.func_cache:
            return self.func_cache[key]
        fvar = f"funcVar{self.func_count}"
        self.func_count += 1
        node = ("v", fvar)
        self.var_spans[fvar] = t.span
        if user is not None:
            self.set_type(node, user[0], t.span, f"the value of '{name}'")
            for (_ref, anode, aspan), type_name in zip(args, user[1], strict=False):
                self.set_type(anode, type_name, aspan, f"argument of '{name}'")
            pred = f"isReturnValueOf{name}"
        else:
            for _ref, anode, aspan in args:
                self.unify(anode, node, aspan, f"argument of '{name}'")
            pred = None
            self.builtin_nodes.append((name, fvar, node, tuple(a[1] for a in args)))
        self.lifted.setdefault(scope, []).append((pred, name, fvar, refs, node, args))
        result = (("v", fvar), node, t.span)
        self.func_cache[key] = result
        return result

    def lift_scope(self, refs) -> int:
        names = {r[1] for r in refs if r[0] == "v"}
        for scope_id, scope in reversed(self.scopes):
            if names & set(scope.values()):
                return scope_id
        # a nested function variable belongs to the scope its own arguments chose
        for scope_id, items in self.lifted.items():
            if any(item[2] in names for item in items):
                return scope_id
        return 0

    # -- sentences
    def sentence(self, s):
        if isinstance(s, ast.Atom):
            return self.atom(s)
        if isinstance(s, ast.Comparison):
            return self.comparison(s.op, s.left, s.right, s.span)
        if isinstance(s, ast.Not):
            return ("not", self.sentence(s.body))
        if isinstance(s, ast.And):
            return ("and", [self.sentence(i) for i in s.items])
        if isinstance(s, ast.Or):
            return ("or", [self.sentence(i) for i in s.items])
        if isinstance(s, ast.Implies):
            return ("imp", self.sentence(s.left), self.sentence(s.right))
        if isinstance(s, ast.Equiv):
            return ("eqv", self.sentence(s.left), self.sentence(s.right))
        if isinstance(s, ast.Indivisible):
            return self.sentence(s.body)
        if isinstance(s, ast.Quantified):
            return self.quantified(s)
        raise TypeError(f"not a sentence: {s!r}")  # pragma: no cover

    def quantified(self, s: ast.Quantified):
        self.scope_count += 1
        scope_id = self.scope_count
        names = {}
        for name in s.variables:
            if name in self.sig.types:
                raise SemanticError(
                    f"'{name}' is a type name and cannot be used as a variable", s.span
                )
            self.rename_count += 1
            names[name] = f"{name}#{self.rename_count}"
            self.var_spans[names[name]] = s.span
        self.scopes.append((scope_id, names))
        body = self.sentence(s.body)
        self.scopes.pop()
        bound = list(names.values())
        kind = "exist" if s.kind == "EXIST" else "forall"
        body, extra = self.wrap_lifted(scope_id, body, existential=kind == "exist")
        return (kind, tuple(bound + extra), body)

    def wrap_lifted(self, scope_id: int, body, existential: bool):
        items = self.lifted.pop(scope_id, [])
        if not items:
            return body, []
        lits = [("rv", item) for item in items]
        fvars = [item[2] for item in items]
        if existential:
            return ("and", [*lits, body]), fvars
        return ("or", [*(("not", lit) for lit in lits), body]), fvars

    def atom(self, a: ast.Atom):
        star = -1
        if a.star:
            star = self.n_stars
            self.n_stars += 1
        op = PREFIX_BUILTINS.get(a.predicate)
        if op is not None:
            if len(a.args) != 2:
                raise ArityError(f"'{a.predicate}' takes 2 arguments, {len(a.args)} given", a.span)
            lit = self.comparison(op, a.args[0], a.args[1], a.span)
            return lit if star < 0 else (*lit[:5], star)
        types = self.sig.predicates.get(a.predicate)
        if types is None:
            if a.predicate in self.sig.functions:
                raise UnknownPredicateError(
                    f"'{a.predicate}' is a function, not a predicate", a.span
                )
            hint = did_you_mean(a.predicate, self.sig.predicates)
            raise UnknownPredicateError(f"unknown predicate '{a.predicate}'{hint}", a.span)
        if len(a.args) != len(types):
            raise ArityError(
                f"predicate '{a.predicate}' takes {len(types)} argument(s), {len(a.args)} given",
                a.span,
            )
        refs, nodes = [], []
        for arg, type_name in zip(a.args, types, strict=False):
            ref, node, span = self.term(arg)
            self.set_type(node, type_name, span, f"argument '{_term_text(arg)}'")
            refs.append(ref)
            nodes.append(node)
        return ("plit", a.predicate, True, tuple(refs), tuple(nodes), star)

    def comparison(self, op: str, left, right, span):
        lref, lnode, lspan = self.term(left)
        rref, rnode, rspan = self.term(right)
        self.unify(lnode, rnode, span, f"'{op}'")
        if op == "!=":
            return ("not", ("plit", "=", True, (lref, rref), (lnode, rnode), -1))
        return ("plit", op, True, (lref, rref), (lnode, rnode), -1)

    # -- finishing
    def type_of(self, node) -> str | None:
        known = self.root_type.get(self.find(node))
        return None if known is None else known[0]

    def finish(self, tree):
        tree, fvars = self.wrap_lifted(0, tree, existential=False)
        var_types: dict[str, str] = {}
        for name, span in self.var_spans.items():
            type_name = self.type_of(("v", name))
            if type_name is None:
                shown = name.split("#")[0]
                raise ArgumentTypeError(f"cannot infer the type of variable '{shown}'", span)
            var_types[name] = type_name
        constants = []
        for node, name, span in self.const_nodes:
            type_name = self.type_of(node)
            if type_name is None:
                raise ArgumentTypeError(f"cannot infer the type of constant '{name}'", span)
            constants.append((type_name, name, span))
        builtins: dict[str, tuple[str, str, tuple[str, ...]]] = {}
        self.builtin_preds: dict[str, str] = {}
        for fname, fvar, node, arg_nodes in self.builtin_nodes:
            ret = self.type_of(node)
            arg_types = tuple(self.type_of(n) for n in arg_nodes)
            pred = "_".join([f"isReturnValueOf{fname}", ret, *arg_types])
            builtins[pred] = (fname, ret, arg_types)
            self.builtin_preds[fvar] = pred
        return self.resolve(tree), var_types, constants, builtins

    def resolve(self, t):
        kind = t[0]
        if kind == "plit":
            _, pred, pos, refs, nodes, star = t
            return ("lit", pred, pos, refs, tuple(self.type_of(n) for n in nodes), star)
        if kind == "rv":
            pred, fname, fvar, refs, node, args = t[1]
            if pred is None:
                pred = self.builtin_preds[fvar]
            types = (self.type_of(node), *(self.type_of(a[1]) for a in args))
            return ("lit", pred, True, (("v", fvar), *refs), types, -1)
        if kind == "not":
            return ("not", self.resolve(t[1]))
        if kind in ("and", "or"):
            return (kind, [self.resolve(c) for c in t[1]])
        if kind in ("imp", "eqv"):
            return (kind, self.resolve(t[1]), self.resolve(t[2]))
        if kind in ("exist", "forall"):
            return (kind, t[1], self.resolve(t[2]))
        raise TypeError(kind)  # pragma: no cover


def _term_text(t) -> str:
    if isinstance(t, ast.FunctionTerm):
        return f"{t.name}(..)"
    return t.name


def type_formula(formula: ast.Formula, sig: Signature) -> TypedFormula:
    """Type-check one formula against the declarations and build its logic tree.

    Raises
    ------
    UnknownPredicateError, ArityError, ArgumentTypeError, SemanticError
        Located at the offending atom or term.
    """
    typer = _Typer(sig, formula.span)
    tree = typer.sentence(formula.sentence)
    tree, var_types, constants, builtins = typer.finish(tree)
    return TypedFormula(tree, var_types, typer.plus_vars, typer.n_stars, constants, builtins)
