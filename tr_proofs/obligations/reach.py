"""Which earlier rules a proved regression reaches: reporting, not proving.

A regression ``G(R ⇒ F ¬R)``, R = active(C, j), proved by kernel rule
*physics progress* through ``G((A W B) ⇒ F B)`` or ``G(A ⇒ F B)`` shows
more than the claim: while rule j stays active, B becomes true, in ε or ε′
of some state m, and R is false at m (premises (c) and (d) of the rule).  The
rules that state can be in are the earlier rules i whose guard is consistent
with B there; those are the ones the picture draws an edge to.  One Z3 check
per earlier rule i::

    Cons(0) ∧ (B[ε_0] ∨ B[ε′_0]) ∧ guard_i(0)        sat: reached   unsat: not reached

The proof does not say that rule j is left *through* that state (the run may
leave it earlier some other way); it says that state comes.  A check that Z3
cannot decide, or an unsat only in a bounded encoding, keeps the rule as
"unknown", never drops it.  Nothing here is trusted and nothing here changes a
verdict: an encoding problem gives no reach at all (None).
"""

from __future__ import annotations

import dataclasses
from typing import Optional

import z3

from ..diagnostics import UnsupportedError
from ..encode.bmc import TraceEncoder
from ..encode.program import value_key
from ..kernel.rules import progress_shape
from ..kernel.theorem import Theorem
from ..lang import ast as A
from ..lang.printer import print_formula
from ..solver import SolverQuery, SolverSettings, decide
from .generate import guard_formula


def physics_reach(kt, call: A.Term, j: int, thm: Theorem, settings: SolverSettings) -> Optional[dict]:
    """The ``reaches`` object of a regression of rule ``j`` of ``call`` proved
    as ``thm`` by physics progress: ``through`` (the assumption's label),
    ``becomes_true`` (its B), ``rules`` (earlier rules whose guard is
    consistent with B), ``unknown`` (earlier rules the check could not
    decide); None when ``thm`` is not by physics progress or the guards cannot
    be encoded."""
    a = _assumption(kt.theory, thm)
    if a is None:
        return None
    _, b, _ = progress_shape(a.formula)
    try:
        encoding = kt.encoding()
        inst = encoding.by_key.get(value_key(call))
        if inst is None:
            return None
        te = TraceEncoder(encoding)
        rules, unknown = [], []
        for i, rule in enumerate(inst.rules[: j - 1], start=1):
            guard = guard_formula(inst, rule)
            q = SolverQuery(f"rule {i}'s guard where {print_formula(b)} holds")
            te.add_state(q, 0)
            q.goal.append(z3.Or(encoding.env_formula(b, 0, {}), encoding.env_formula(b, 1, {})))
            q.goal.append(encoding.state_formula(guard, 0, {}))
            v = decide(q, dataclasses.replace(settings, minimise=False))  # only sat or not is reported, no core
            if v.status == "sat":
                rules.append(i)
            elif v.status == "unknown" or encoding.restrictions:
                unknown.append(i)  # not decided (or unsat only in a bounded encoding): kept
    except UnsupportedError:
        return None
    return {"through": a.tag, "becomes_true": print_formula(b), "rules": rules, "unknown": unknown}


def _assumption(theory, thm: Theorem):
    """The physics assumption ``thm`` (or its first premise chain) was proved through."""
    while thm is not None:
        for a in theory.of_kind("physics"):
            if progress_shape(a.formula) is not None and thm.rule == f"physics progress by {a.tag}":
                return a
        thm = thm.premises[0] if thm.premises else None
    return None
