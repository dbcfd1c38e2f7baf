"""Exact finite representatives for numeric percept arguments.

A percept such as ``see_object(num, dir)`` has infinitely many possible facts,
but when every use of its ``num`` argument compares it with constants
(``see_object(Dist, centre) & Dist =< 0.5``), two values that compare alike
with every constant are interchangeable: no guard, relation or formula can
tell a store holding one from the store holding the other.  Then one
representative value per *region* (a class of values that compare alike with
all the constants) represents every fact exactly, and the percept needs no
bounded fact slots.

:func:`numeric_regions` decides, per percept argument of type num or int,
whether that holds, conservatively: every occurrence of the argument in the
program's rules and in the theory's formulas must be an anonymous variable, a
number, or a variable whose every other occurrence in its rule is a comparison
with a number.  Anything else (the value passed to a relation, used in an
action, compared with a variable, bound by a formula's quantifier) leaves the
percept to fact slots.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Iterable, Iterator, Optional

from ..lang import ast as A
from ..program.model import Program
from ..lang import formula as L

NUMERIC = ("num", "int", "nat")
COMPARISONS = ("<", ">", "=<", ">=", "=", "\\=", "==", "\\==", "=:=", "=\\=")


def numeric_regions(program: Program, formulas: Iterable[L.Formula] = ()) -> dict[tuple[str, int], tuple[A.Num, ...]]:
    """For each (percept, argument position) of a numeric type whose uses are
    all comparisons with constants: one representative per region."""
    positions: dict[tuple[str, int], str] = {}
    for name, info in program.percepts.items():
        for k, p in enumerate(info.sig.params):
            t = p.base_type
            if isinstance(t, A.TypeName) and not t.args and t.name in NUMERIC:
                positions[(name, k)] = t.name
    if not positions:
        return {}
    constants: dict[tuple[str, int], set[Fraction]] = {key: set() for key in positions}
    spoiled: set[tuple[str, int]] = set()
    for scope in _program_scopes(program):
        _analyse(scope, positions, constants, spoiled, frozenset())
    for f in formulas:
        for g in L.subformulas(f):
            if isinstance(g, L.Bel):
                _analyse(_Scope([g.query], [], []), positions, constants, spoiled, _formula_vars(f))
            elif isinstance(g, (L.Do, L.Active)):
                continue
    out = {}
    for key, type_name in positions.items():
        if key not in spoiled:
            out[key] = representatives(sorted(constants[key]), type_name)
    return out


def representatives(cs: list[Fraction], type_name: str) -> tuple[A.Num, ...]:
    """One value per class of values that compare alike with every constant."""
    is_int = type_name != "num"
    candidates: set[Fraction] = set()
    if not cs:
        candidates.add(Fraction(0))
    for c in cs:
        floor = Fraction(c.numerator // c.denominator)
        candidates |= {c, c - 1, c + 1, floor, floor + 1, floor - 1}
    for a, b in zip(cs, cs[1:]):
        candidates.add((a + b) / 2)
    if is_int:
        candidates = {x for x in candidates if x.denominator == 1}
    if type_name == "nat":
        candidates = {x for x in candidates if x >= 0} or {Fraction(0)}
    seen: dict[tuple, Fraction] = {}
    for x in sorted(candidates, key=lambda v: (abs(v), v)):
        sig = tuple((x > c) - (x < c) for c in cs)
        seen.setdefault(sig, x)
    return tuple(A.Num(v, is_int, "") for v in sorted(seen.values()))


class _Scope:
    """The parts of one rule that share its variables."""

    def __init__(self, conditions: list[A.Condition], terms: list[A.Term], outputs: list[A.Term]):
        self.conditions = conditions
        self.terms = terms  # other terms of the rule (heads, results, actions)
        self.outputs = outputs


def _program_scopes(program: Program) -> Iterator[_Scope]:
    for info in program.relations.values():
        for r in info.rules:
            yield _Scope([c for c in (r.guard, r.body) if c is not None], [r.head], [])
    for info in program.functions.values():
        for r in info.rules:
            yield _Scope([c for c in (r.guard,) if c is not None], [r.head, r.result], [])
    for info in program.procedures.values():
        params = list(info.definition.params) if info.definition is not None else []
        for rule in info.rules:
            conds = [rule.guard] + ([rule.while_cond] if rule.while_cond is not None else [])
            terms = list(params)
            if rule.action is not None:
                terms += list(rule.action.items) + [item for item, _ in rule.action.timed or ()]
                terms += [d for _, d in rule.action.timed or () if d is not None]
            if rule.min_time is not None:
                terms.append(rule.min_time)
            yield _Scope(conds, terms, [])


def _analyse(scope: _Scope, positions, constants, spoiled, outer_vars: frozenset) -> None:
    # the variables standing at a numeric percept position, and where
    watched: dict[str, set[tuple[str, int]]] = {}
    for cond in scope.conditions:
        for q in _queries(cond):
            term = q.term
            if not isinstance(term, A.Compound):
                continue
            for k, arg in enumerate(term.args):
                key = (term.functor, k)
                if key not in positions:
                    continue
                if isinstance(arg, A.Var):
                    if arg.anonymous:
                        continue
                    if arg.name in outer_vars:
                        spoiled.add(key)
                        continue
                    watched.setdefault(arg.name, set()).add(key)
                elif isinstance(arg, A.Num):
                    constants[key].add(arg.value)
                else:
                    spoiled.add(key)
    if not watched:
        return
    # every other occurrence of a watched variable must compare it with a number
    for name, keys in watched.items():
        found: list[Fraction] = []
        ok = True
        seen_positions = 0
        for cond in scope.conditions:
            for occurrence in _occurrences(cond, name, positions):
                kind, value = occurrence
                if kind == "position":
                    seen_positions += 1
                elif kind == "compare":
                    found.append(value)
                else:
                    ok = False
        for t in scope.terms + scope.outputs:
            if name in set(A.term_vars(t)):
                ok = False
        if seen_positions != 1:
            ok = False  # the value of one fact compared with another's
        for key in keys:
            if ok:
                constants[key].update(found)
            else:
                spoiled.add(key)


def _occurrences(cond: A.Condition, name: str, positions) -> Iterator[tuple[str, Optional[Fraction]]]:
    if isinstance(cond, A.Query):
        term = cond.term
        if isinstance(term, A.Compound):
            for k, arg in enumerate(term.args):
                if isinstance(arg, A.Var) and arg.name == name:
                    yield ("position", None) if (term.functor, k) in positions else ("other", None)
                elif name in set(A.term_vars(arg)):
                    yield ("other", None)
        elif name in set(A.term_vars(term)):
            yield ("other", None)
    elif isinstance(cond, A.Comparison):
        l, r = cond.left, cond.right
        if cond.op in COMPARISONS and isinstance(l, A.Var) and l.name == name and isinstance(r, A.Num):
            yield ("compare", r.value)
        elif cond.op in COMPARISONS and isinstance(r, A.Var) and r.name == name and isinstance(l, A.Num):
            yield ("compare", l.value)
        elif name in set(A.term_vars(l)) | set(A.term_vars(r)):
            yield ("other", None)
    elif isinstance(cond, A.Conj):
        for c in cond.items:
            yield from _occurrences(c, name, positions)
    elif isinstance(cond, (A.Negation, A.Once)):
        yield from _occurrences(cond.body, name, positions)
    elif isinstance(cond, A.ExistsCond):
        yield from _occurrences(cond.body, name, positions)
    elif isinstance(cond, A.ForallCond):
        yield from _occurrences(cond.antecedent, name, positions)
        yield from _occurrences(cond.consequent, name, positions)
    elif isinstance(cond, (A.Truth,)):
        return
    else:
        # a construct this analysis does not read: assume the worst
        yield ("other", None)


def _queries(cond: A.Condition) -> Iterator[A.Query]:
    if isinstance(cond, A.Query):
        yield cond
    elif isinstance(cond, A.Conj):
        for c in cond.items:
            yield from _queries(c)
    elif isinstance(cond, (A.Negation, A.Once, A.ExistsCond)):
        yield from _queries(cond.body)
    elif isinstance(cond, A.ForallCond):
        yield from _queries(cond.antecedent)
        yield from _queries(cond.consequent)


def _formula_vars(f: L.Formula) -> frozenset:
    names: set[str] = set()
    for g in L.subformulas(f):
        if isinstance(g, (L.Forall, L.Exists)):
            names |= {v.name for v in g.vars}
    return frozenset(names)
