"""Formulas of the paper's logic: state formulas and LTL over TeleoR traces.

State formulas talk about one TeleoR state (ε, β, ε′):

* ``bel Q``: the QuLog condition Q has a solution in β (formula variables are
  substituted first, the rest of Q's variables are existential);
* ``do A``: A is one of β's ``do`` facts (closed world);
* ``active(C, N)``: C is executing and rule N is its active rule;
* comparisons of environment expressions, ``rot_spd = 0.5``, ``rot_spd' = K``
  (unprimed read in ε, primed in ε′), and bare boolean env variables;

combined with the connectives, rigid quantifiers ``forall``/``exists`` and the
temporal operators X G F U W.  ``E |- P`` (:class:`Entails`) is the paper's
assertion form, used by sensor and action assumptions and meaning G(E ⇒ P) at
every state.

Formula nodes are frozen dataclasses with source spans (not compared), like the
program AST in :mod:`tr_proofs.lang.ast`; terms inside formulas are that
module's terms, with :class:`EnvRef` for environment variables.
"""

from __future__ import annotations

from dataclasses import field
from typing import Iterator, Optional

from ..diagnostics import InputError, Span, UnsupportedError
from . import ast as A
from .ast import MAX_NESTING, Condition, Term, TypeExpr
from .classcode import ClassCode

#: the compiled methods of this module's dataclasses (lang/classcode.py)
_classes = ClassCode(__name__)
dataclass = _classes.dataclass


def _span() -> Optional[Span]:
    return field(default=None, compare=False, repr=False, kw_only=True)


@dataclass(frozen=True)
class EnvRef(Term):
    """An environment variable; ``primed`` reads it in ε′ (in a physics
    assumption there is only one environment per position and no primes)."""

    name: str
    primed: bool = False


@dataclass(frozen=True)
class Formula:
    span: Optional[Span] = _span()


@dataclass(frozen=True)
class BoolConst(Formula):
    value: bool


@dataclass(frozen=True)
class Prop(Formula):
    """A bare name in formula position; resolved to a boolean env variable."""

    name: str
    primed: bool = False


@dataclass(frozen=True)
class Compare(Formula):
    """``L op R`` over environment expressions, numbers, atoms and formula
    variables; op one of ``= \\= < > =< >=`` (``!=`` and ``≠`` read as ``\\=``)."""

    op: str
    left: Term
    right: Term


@dataclass(frozen=True)
class Bel(Formula):
    """``bel Q``: Q has a solution in β.  ``guard``: Q is a rule's guard in a
    generated obligation (completeness), where a run-time error in Q reads as
    no solution because the obligation also needs ``G ¬raises(C)``; in any
    formula a user writes, a Q that may stop with an error is not encoded."""

    query: Condition
    guard: bool = False


@dataclass(frozen=True)
class Do(Formula):
    action: Term


@dataclass(frozen=True)
class Active(Formula):
    call: Term
    rule: int


@dataclass(frozen=True)
class Raises(Formula):
    """The run-time evaluation of ``call``'s rules may stop with an error (a
    ``fun`` with no rule for its arguments, a division by zero).  Internal:
    there is no syntax for it; completeness needs ``G ¬raises(C)``."""

    call: Term


@dataclass(frozen=True)
class Not(Formula):
    arg: Formula


@dataclass(frozen=True)
class And(Formula):
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Or(Formula):
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Implies(Formula):
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Iff(Formula):
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Entails(Formula):
    """``E |- P``: at every state, E implies P (sensor and action assertions)."""

    left: Formula
    right: Formula


@dataclass(frozen=True)
class QVar:
    """A quantified variable; ``type`` None until inferred."""

    name: str
    type: Optional[TypeExpr] = None
    span: Optional[Span] = _span()


@dataclass(frozen=True)
class Forall(Formula):
    vars: tuple[QVar, ...]
    body: Formula


@dataclass(frozen=True)
class Exists(Formula):
    vars: tuple[QVar, ...]
    body: Formula


@dataclass(frozen=True)
class Next(Formula):
    arg: Formula


@dataclass(frozen=True)
class Always(Formula):
    arg: Formula


@dataclass(frozen=True)
class Eventually(Formula):
    arg: Formula


@dataclass(frozen=True)
class Until(Formula):
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Unless(Formula):
    """Weak until, the paper's W: ``A W B`` is ``(A U B) | G A``."""

    left: Formula
    right: Formula


UNARY_TEMPORAL = (Next, Always, Eventually)
BINARY_TEMPORAL = (Until, Unless)
BINARY = (And, Or, Implies, Iff, Entails, Until, Unless)
QUANTIFIERS = (Forall, Exists)


def children(f: Formula) -> tuple[Formula, ...]:
    if isinstance(f, (Not, Next, Always, Eventually)):
        return (f.arg,)
    if isinstance(f, BINARY):
        return (f.left, f.right)
    if isinstance(f, QUANTIFIERS):
        return (f.body,)
    return ()


def subformulas(f: Formula) -> Iterator[Formula]:
    yield f
    for c in children(f):
        yield from subformulas(c)


def is_temporal(f: Formula) -> bool:
    return any(isinstance(g, UNARY_TEMPORAL + BINARY_TEMPORAL) for g in subformulas(f))


def conj(items: list[Formula]) -> Formula:
    return _chain(And, list(items), BoolConst(True))


def disj(items: list[Formula]) -> Formula:
    return _chain(Or, list(items), BoolConst(False))


#: up to this many items a chain is left-nested, as written; a longer one is a
#: balanced tree, the shape the parser gives the same chain written out, so
#: that a generated chain of any length nests about log2(n) deep
SHORT_CHAIN = 16


def _chain(op, items: list[Formula], empty: Formula) -> Formula:
    if not items:
        return empty
    if len(items) <= SHORT_CHAIN:
        out = items[0]
        for item in items[1:]:
            out = op(out, item)
        return out

    def build(lo: int, hi: int) -> Formula:  # recursion depth log2(n)
        if hi - lo == 1:
            return items[lo]
        mid = (lo + hi) // 2
        return op(build(lo, mid), build(mid, hi))

    return build(0, len(items))


def abbreviate(f: Formula, definitions: dict[str, Formula]) -> Formula:
    """``f`` with every subformula that is a definition's body folded back into
    the definition's name (proof scripts' ``define NAME = ...``), for display."""
    from dataclasses import fields, replace

    for name, body in definitions.items():
        if f == body:
            return Prop(name)
    changes = {}
    for fl in fields(f):
        v = getattr(f, fl.name)
        if isinstance(v, Formula):
            changes[fl.name] = abbreviate(v, definitions)
    return replace(f, **changes) if changes else f


# ------------------------------------------------- definitions, capture-avoiding


def _map_nodes(x, fn):
    """``x`` with ``fn`` applied bottom-up to every dataclass node inside it
    (formulas, terms, conditions, quantified variables), tuples included."""
    from dataclasses import fields, is_dataclass, replace

    if isinstance(x, tuple):
        return tuple(_map_nodes(y, fn) for y in x)
    if not is_dataclass(x) or isinstance(x, type):
        return x
    changes = {}
    for fl in fields(x):
        if fl.name == "span":
            continue
        v = getattr(x, fl.name)
        w = _map_nodes(v, fn)
        if w is not v:
            changes[fl.name] = w
    return fn(replace(x, **changes) if changes else x)


def _binder_names(node) -> tuple[str, ...]:
    """The variable names a QuLog condition node binds by name (``exists X``,
    ``forall X``, ``N of X``)."""
    if isinstance(node, (A.ExistsCond, A.ForallCond, A.NOf)):
        return tuple(node.vars)
    return ()


def variable_names(x) -> set[str]:
    """Every variable name in a formula (or term, or condition): free, bound
    by a formula quantifier, or local to a ``bel`` query."""
    names: set[str] = set()

    def note(node):
        if isinstance(node, A.Var) and not node.anonymous:
            names.add(node.name)
        elif isinstance(node, QVar):
            names.add(node.name)
        names.update(_binder_names(node))
        return node

    _map_nodes(x, note)
    return names


def rename_variables(x, mapping: dict[str, str]):
    """``x`` with every variable named in ``mapping`` renamed, uniformly: uses,
    formula binders and QuLog binders alike.  With fresh target names this is
    an alpha-renaming (it keeps the meaning of everything but what refers to
    the renamed names from outside ``x``)."""
    from dataclasses import replace

    if not mapping:
        return x

    def rename(node):
        if isinstance(node, A.Var) and node.name in mapping:
            return replace(node, name=mapping[node.name])
        if isinstance(node, QVar) and node.name in mapping:
            return replace(node, name=mapping[node.name])
        if _binder_names(node) and any(v in mapping for v in node.vars):
            return replace(node, vars=tuple(mapping.get(v, v) for v in node.vars))
        return node

    return _map_nodes(x, rename)


def fresh_name(base: str, taken: set[str]) -> str:
    """``base`` with the smallest number suffix that is not in ``taken``."""
    stem = base.rstrip("0123456789") or base
    n = 1
    while f"{stem}{n}" in taken:
        n += 1
    return f"{stem}{n}"


def substitute_condition_capture_free(c: Condition, values: dict[str, Term]) -> Condition:
    """``c`` with the free variables named in ``values`` replaced by their
    terms, capture-avoiding: where a ``forall``/``exists`` of ``c`` binds a name
    that occurs in a replacement term, that binder (and what it binds) is first
    renamed to a fresh name, so the replacement keeps referring to what it
    referred to outside ``c``.  (:func:`~tr_proofs.lang.ast.substitute_condition`
    skips the bound names but does not rename: ``forall W (on(W, X) => W = b2)``
    with X := W would become ``forall W (on(W, W) => W = b2)``.)  A condition
    it cannot substitute into exactly (``N of``, an opaque condition, a term
    whose variables the term substitution does not reach) is refused.

    >>> from ..syntax.parser import parse_formula
    >>> from ..lang.printer import print_condition
    >>> g = parse_formula("bel (forall W (on(W, X) => W = b2))").query
    >>> print_condition(substitute_condition_capture_free(g, {"X": A.Var("W")}))
    'forall W1 (on(W1, W) => W1 = b2)'
    """
    taken = variable_names(c) | set(values) | {n for v in values.values() for n in A.term_vars(v)}
    return _substitute(c, values, taken)


def _substitute(c: Condition, values: dict[str, Term], taken: set[str]) -> Condition:
    from dataclasses import replace

    present = variable_names(c)
    values = {k: v for k, v in values.items() if k in present}
    if not values:
        return c

    def term(t: Term) -> Term:
        out = A.substitute_term(t, values)
        left = set(A.term_vars(out)) & {k for k, v in values.items() if not (isinstance(v, A.Var) and v.name == k)}
        if left:
            raise UnsupportedError(f"substituting for {', '.join(sorted(left))} inside {type(t).__name__}", getattr(t, "span", None))
        return out

    if isinstance(c, A.Query):
        return A.Query(term(c.term), span=c.span)
    if isinstance(c, A.Comparison):
        return A.Comparison(c.op, term(c.left), term(c.right), span=c.span)
    if isinstance(c, A.TypeTest):
        return A.TypeTest(term(c.term), c.type, span=c.span)
    if isinstance(c, A.Conj):
        return A.Conj(tuple(_substitute(i, values, taken) for i in c.items), span=c.span)
    if isinstance(c, (A.Negation, A.Once)):
        return replace(c, body=_substitute(c.body, values, taken))
    if isinstance(c, (A.ExistsCond, A.ForallCond)):
        inner = {k: v for k, v in values.items() if k not in c.vars}
        incoming = {n for v in inner.values() for n in A.term_vars(v)}
        clash = [v for v in c.vars if v in incoming]
        if clash:
            mapping = {}
            for name in clash:
                mapping[name] = fresh_name(name, taken)
                taken.add(mapping[name])
            c = rename_variables(c, mapping)
        if isinstance(c, A.ExistsCond):
            return A.ExistsCond(c.vars, _substitute(c.body, inner, taken), span=c.span)
        return A.ForallCond(c.vars, _substitute(c.antecedent, inner, taken), _substitute(c.consequent, inner, taken),
                            span=c.span)
    if isinstance(c, A.Truth):
        return c
    raise UnsupportedError(f"substitution into {type(c).__name__}", getattr(c, "span", None))


class DefinitionCycle(Exception):
    """A definition that refers to itself, directly or through others."""

    def __init__(self, chain: tuple[str, ...]):
        super().__init__(" -> ".join(chain))
        self.chain = chain


def expand_definitions(f: Formula, definitions: dict[str, Formula], *, bound: frozenset = frozenset(),
                       chain: tuple[str, ...] = (), depth: int = 0, use: Optional[Span] = None) -> Formula:
    """``f`` with every use of a definition (a bare name, :class:`Prop`) replaced
    by its body, without capture.

    A body is closed but for the variables local to its ``bel`` queries (the
    rest of a ``bel`` query's variables are existential there).  Put under a
    quantifier of ``f`` that binds the same name, such a variable would be
    captured (``exists R. (R = left & any_far)`` with ``any_far = bel
    see(bottle, far, R)`` would mean ``bel see(bottle, far, left)``), so every
    variable of the body that a binder around the use also binds is first
    renamed to a fresh name: substitution is capture-avoiding.

    Definitions used through more than :data:`MAX_NESTING` others, or an
    expansion nested deeper than that, are an :class:`InputError` at the use.

    >>> from ..syntax.parser import parse_formula
    >>> body = parse_formula("bel see(bottle, far, R)")
    >>> f = expand_definitions(parse_formula("exists R. (R = left & any_far)"), {"any_far": body})
    >>> from ..lang.printer import print_formula
    >>> print_formula(f)
    'exists R. R = left & bel see(bottle, far, R1)'
    """
    from dataclasses import fields, replace

    if isinstance(f, Prop) and not f.primed and f.name in definitions:
        use = f.span if not chain else use  # where the outermost definition is used
        if f.name in chain:
            raise DefinitionCycle(chain[chain.index(f.name):] + (f.name,))
        if len(chain) >= MAX_NESTING:
            raise InputError.at(use, f"definitions nested more than {MAX_NESTING} deep: {chain[0]} uses {f.name} "
                                f"through {len(chain) - 1} others", "use fewer intermediate definitions")
        body = definitions[f.name]
        clash = variable_names(body) & set(bound)
        if clash:
            taken = set(bound) | variable_names(body)
            mapping = {}
            for name in sorted(clash):
                new = fresh_name(name, taken)
                taken.add(new)
                mapping[name] = new
            body = rename_variables(body, mapping)
        return expand_definitions(body, definitions, bound=bound, chain=chain + (f.name,), depth=depth, use=use)
    if depth > MAX_NESTING:
        raise InputError.at(use or f.span, f"with its definitions expanded, this formula is nested more than {MAX_NESTING} deep",
                            "state the property in smaller parts (lemmas)")
    inner = bound | {v.name for v in f.vars} if isinstance(f, (Forall, Exists)) else bound
    changes = {}
    for fl in fields(f):
        v = getattr(f, fl.name)
        if isinstance(v, Formula):
            w = expand_definitions(v, definitions, bound=inner, chain=chain, depth=depth + 1, use=use)
            if w is not v:
                changes[fl.name] = w
    return replace(f, **changes) if changes else f


# a formula whose definitions expand to more subformulas than this is refused:
# a chain ``define d2 = d1 & d1`` doubles with each link, and the expansion is
# a tree (it is resolved, encoded and printed node by node)
MAX_EXPANDED_SUBFORMULAS = 10_000


def expanded_size(f: Formula, definitions: dict[str, Formula], sizes: Optional[dict[str, int]] = None) -> int:
    """The number of subformulas of ``f`` once every definition is expanded,
    computed without expanding: each definition's size once, from the sizes of
    the definitions it uses (linear in the definitions' own sizes).  A
    definition on a cycle counts as one (expanding it reports the cycle).
    ``sizes``: the definitions' sizes known already, kept and extended (the
    same ``definitions`` each time).

    >>> from ..syntax.parser import parse_formula
    >>> defs = {"d0": parse_formula("x > 0")}
    >>> for k in range(1, 40):
    ...     defs[f"d{k}"] = parse_formula(f"d{k - 1} & d{k - 1}")
    >>> expanded_size(parse_formula("not d39"), defs) == 1 + (2 ** 40 - 1)
    True
    """
    sizes = {} if sizes is None else sizes

    def own(g: Formula) -> int:
        total, stack = 0, [g]
        while stack:
            h = stack.pop()
            if isinstance(h, Prop) and not h.primed and h.name in definitions:
                total += sizes.get(h.name, 1)
            else:
                total += 1
                stack.extend(children(h))
        return total

    # the definitions f reaches, each after those it uses (an iterative post-order)
    order: list[str] = []
    seen: set[str] = set()
    stack = [(name, False) for name in reversed(definitions_used(f, definitions))]
    while stack:
        name, after = stack.pop()
        if after:
            order.append(name)
            continue
        if name in seen or name in sizes:
            continue
        seen.add(name)
        stack.append((name, True))
        stack.extend((m, False) for m in reversed(definitions_used(definitions[name], definitions))
                     if m not in seen and m not in sizes)
    for name in order:
        sizes[name] = own(definitions[name])
    return own(f)


def definitions_used(f: Formula, names) -> list[str]:
    """The names among ``names`` that ``f`` uses as formulas (bare names), in order."""
    out: list[str] = []
    for g in subformulas(f):
        if isinstance(g, Prop) and not g.primed and g.name in names and g.name not in out:
            out.append(g.name)
    return out


_classes.save()
