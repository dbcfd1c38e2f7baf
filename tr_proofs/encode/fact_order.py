"""The first solution of a sub-query over one percept, in the order the facts
arrived.

The runtime keeps a belief store's percept facts in arrival order and tries
them in that order (runtime/store.py), so where a ``fun``'s guard, a ``::``
guard or a ``once`` reads a percept fact with an argument left open,

    scan(front) :: front(D) -> D

the value is the one of the *earliest* matching fact.  The percept handler may
deliver the facts of a batch in any order, so the encoding gives every fact of
every percept of a symbolic state an *arrival rank*, an unconstrained Z3
integer; the facts of one percept arrive in the order of (rank, position in
the layout), a total order, and every total order of the facts present is
such an order (rank = place in the batch).  One rank per fact and state,
shared by every query of that state, so that two queries of one percept in one
state agree, as they do in the runtime's one store.  Then

    s holds    ∀t ≠ s. t holds ⇒ (rank_s, pos_s) < (rank_t, pos_t)
    -------------------------------------------------------------- (first)
                  s is the first solution of the sub-query

This is exact only where the runtime's solutions of the sub-query come in the
order of one percept query's facts, one solution per fact: the sub-query is a
conjunction with exactly one positive percept query, every other conjunct a
test that has at most one solution (a comparison other than ``in``, ``not``,
``forall``, ``true``), and the encoding's solutions use pairwise different
facts of that percept, one each.  Anything else is left to the caller, which
refuses it as before.  A counterexample lists each percept's facts by rank
(search/decode.py), so the runtime replays the choice the model made, and
:func:`~tr_proofs.search.decode.pin_trace` pins the ranks of an explicit
trace to its facts' places.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Optional

import z3

from ..lang import ast as A

# conditions with at most one solution in the runtime (tests, not generators)
_TESTS = (A.Negation, A.ForallCond, A.Truth)


def one_percept_enumeration(cond: Optional[A.Condition], program) -> Optional[str]:
    """The percept whose facts the runtime's solutions of ``cond`` follow, one
    solution per fact, or None when the shape is not that.

    >>> from tr_proofs.syntax.parser import parse_program
    >>> from tr_proofs.program.model import build_program
    >>> from tr_proofs.diagnostics import DiagnosticSink
    >>> text = "percept front(num), near()\\nrel r(?num)\\nr(1)\\nf(X) :: front(D) & D > 1 -> D\\nf(X) :: front(D) & r(D) -> D"
    >>> module = parse_program(text)
    >>> prog = build_program([module], DiagnosticSink())
    >>> [one_percept_enumeration(rule.guard, prog) for rule in prog.functions["f"].rules]
    ['front', None]
    """
    items = cond.items if isinstance(cond, A.Conj) else (cond,)
    percepts: list[str] = []
    for item in items:
        if isinstance(item, A.Query) and isinstance(item.term, (A.Compound, A.Atom)):
            name = A.call_key(item.term)[0]
            if name not in program.percepts:
                return None
            percepts.append(name)
        elif isinstance(item, A.Comparison):
            if item.op == "in":
                return None
        elif not isinstance(item, _TESTS):
            return None
    return percepts[0] if len(percepts) == 1 else None


def first_by_arrival(sols: list, cond: Optional[A.Condition], ps, program) -> Optional[list]:
    """Each solution constrained to be the first in arrival order (rule
    (first) above), or None when that would not be exact: the condition's
    shape, a percept source without arrival ranks (a survey), or solutions
    that do not use one fact each of pairwise different facts."""
    name = one_percept_enumeration(cond, program)
    arrival = getattr(ps, "arrival", None)
    if name is None or arrival is None:
        return None
    places = []
    for s in sols:
        if len(s.support) != 1 or s.support[0][0] != name:
            return None
        place = arrival(name, s.support[0][1])
        if place is None:
            return None
        places.append(place)
    if len({pos for _, pos in places}) != len(places):
        return None
    out = []
    for i, s in enumerate(sols):
        rank, pos = places[i]
        earlier = []
        for j, t in enumerate(sols):
            if j != i:
                other, opos = places[j]
                before = rank < other if pos > opos else rank <= other
                earlier.append(z3.Implies(t.constraint, before))
        out.append(replace(s, constraint=z3.And(s.constraint, *earlier)))
    return out
