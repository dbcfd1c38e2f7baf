"""From a Z3 model back to a TeleoR trace, re-checked by the reference semantics.

:func:`decode_lasso` reads the environment before and after each step, the
percept facts of each belief store and the loop start from a model of a
:class:`~tr_proofs.encode.bmc.LassoQuery`.  Where the model chose one of
several first inferable instances, the facts of the chosen solution are put
first in the store, so that the runtime's Prolog-order evaluation picks the
same one.

:func:`confirm` evaluates the decoded lasso with
:class:`~tr_proofs.logic.semantics.TraceSemantics`: the firings must be the
model's, every assumption must hold and the property must fail.  A trace the
reference semantics does not confirm is never reported as a counterexample.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import z3

from ..diagnostics import InternalError
from ..lang import ast as A
from ..lang.printer import print_term
from ..logic import formula as L
from ..logic.semantics import LassoTrace, TraceSemantics, TraceState, value_equal
from .state import TheoryEncoding
from .symbolic import ZVal


@dataclass
class DecodedLasso:
    trace: LassoTrace
    rigid: dict[str, A.Term]
    model_firings: list[list[tuple[str, int]]]  # per state: (call, rule) by the model


def _value(model: z3.ModelRef, expr, sorts, type_) -> A.Term:
    return sorts.decode(model.eval(expr, model_completion=True), type_)


def decode_states(enc: TheoryEncoding, model: z3.ModelRef, n: int) -> tuple[list[TraceState], list[list[tuple[str, int]]]]:
    states: list[TraceState] = []
    firings: list[list[tuple[str, int]]] = []
    for i in range(n):
        st = enc.state(i)
        env = {name: _value(model, st.env[name], enc.sorts, var.type) for name, var in enc.theory.env.items()}
        post = {name: _value(model, st.post[name], enc.sorts, var.type) for name, var in enc.theory.env.items()}
        facts = st.percepts.decode(model)
        chosen: list[A.Term] = []
        fired: list[tuple[str, int]] = []
        for inst in enc.instances:
            for schema in enc.schemas[inst.key]:
                act = st.active[(inst.key, schema.index)]
                if not z3.is_true(model.eval(act, model_completion=True)):
                    continue
                fired.append((inst.key, schema.index))
                for ch in st.choices[(inst.key, schema.index)]:
                    # only a rule with several possible actions depends on which
                    # solution comes first; its chosen one is put first
                    if ch.sel is None or not z3.is_true(model.eval(ch.sel, model_completion=True)):
                        continue
                    for sol in ch.solutions:
                        if z3.is_true(model.eval(sol.constraint, model_completion=True)):
                            for name, vals in sol.support:
                                args = tuple(_support_value(model, v, enc) for v in vals)
                                fact = A.Compound(name, args)
                                if not any(value_equal(fact, c) for c in chosen):
                                    chosen.append(fact)
                            break
                    break
        ordered = list(chosen) + [f for f in facts if not any(value_equal(f, c) for c in chosen)]
        states.append(TraceState(env, tuple(ordered), post))
        firings.append(fired)
    return states, firings


def _support_value(model, v, enc) -> A.Term:
    if isinstance(v, ZVal):
        return enc.sorts.decode(model.eval(v.expr, model_completion=True), v.type)
    return v


def decode_lasso(enc: TheoryEncoding, lq, model: z3.ModelRef) -> DecodedLasso:
    states, firings = decode_states(enc, model, lq.k)
    loop = lq.loop.loop_start(model)
    rigid = {name: enc.sorts.decode(model.eval(c, model_completion=True), t) for name, c, t in lq.rigid.names}
    return DecodedLasso(LassoTrace(tuple(states), loop), rigid, firings)


@dataclass
class Confirmation:
    ok: bool
    problems: list[str] = field(default_factory=list)
    choice_mismatch: bool = False


def confirm(enc: TheoryEncoding, decoded: DecodedLasso, prop: Optional[L.Formula]) -> Confirmation:
    sem = TraceSemantics(enc.theory, enc.task, decoded.trace)
    problems: list[str] = []
    mismatch = False
    for i, fired in enumerate(decoded.model_firings):
        ev = sem.evaluation(i)
        ref = [(print_term(f.call), f.rule) for f in ev.firings]
        if ref != fired:
            mismatch = True
            problems.append(f"state {i}: the model fires {_show(fired)} but the runtime fires {_show(ref)}")
    for v in sem.violations():
        problems.append(str(v))
    if prop is not None:
        env = dict(decoded.rigid)
        body, env = _strip_rigid(prop, env)
        if sem.holds(body, env):
            problems.append("the property holds on the decoded trace")
    return Confirmation(not problems, problems, mismatch and len(problems) == sum(1 for p in problems if "fires" in p))


def _strip_rigid(prop: L.Formula, env: dict):
    # the negated property's existential rigid variables were fixed by the model:
    # ¬∀x.φ is witnessed by the x the model chose, so check φ at that x
    f = prop
    while isinstance(f, L.Forall) and L.is_temporal(f.body) and all(v.name in env for v in f.vars):
        f = f.body
    return f, env


def _show(fired) -> str:
    return " > ".join(f"{c}#{r}" for c, r in fired) or "nothing"
