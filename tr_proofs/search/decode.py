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

A program with ``min_time`` or a timed sequence needs a clock, and the
encoding keeps none (it over-approximates those rules: a held rule may stay
held, any element of a sequence may be current).  :func:`confirm` then gives
the decoded lasso times itself (:func:`clocked_candidates`): a few schedules
of the agent's re-evaluations (each step at the next timeout, or halfway to
it), each with the loop unrolled up to twice (the same infinite run: a rule
held into the loop may settle after one lap, a timed sequence repeat over
two), and reports the first that the
reference semantics confirms *as a run of the clock*: times strictly
increasing, no timeout skipped, and the loop repeating shifted in time
(:meth:`~tr_proofs.logic.semantics.TraceSemantics.history_problem`), so its
times diverge: never a Zeno run.  The model's firings are not compared there
(the model's clock-free choice of held rules is not the runtime's): what is
reported is the runtime's own run, on which every assumption holds and the
property fails.
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from fractions import Fraction
from typing import Optional

import z3

from ..diagnostics import InputError, InternalError, RuntimeEvalError, UnsupportedError
from ..lang import ast as A
from ..lang.classcode import dataclass
from ..lang.printer import print_term
from ..lang import formula as L
from ..logic.semantics import LassoTrace, TraceSemantics, TraceState, value_equal
from ..encode.program import SymbolicItem, value_key
from ..encode.state import TheoryEncoding
from ..encode.symbolic import ZVal
from ..solver import true_in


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
                if not true_in(model, act):
                    continue
                fired.append((inst.text, schema.index))  # as written; compared by value below
                for ch in st.choices[(inst.key, schema.index)]:
                    # only a rule with several possible actions depends on which
                    # solution comes first; its chosen one is put first
                    if ch.sel is None or not true_in(model, ch.sel):
                        continue
                    for sol in ch.solutions:
                        if true_in(model, sol.constraint):
                            for name, vals in sol.support:
                                args = tuple(_support_value(model, v, enc) for v in vals)
                                fact = A.Compound(name, args)
                                if not any(value_equal(fact, c) for c in chosen):
                                    chosen.append(fact)
                            break
                    break
        ordered = list(chosen) + [f for f in facts if not any(value_equal(f, c) for c in chosen)]
        ordered = _by_arrival(ordered, st.percepts, model, enc)
        states.append(TraceState(env, tuple(ordered), post))
        firings.append(fired)
    return states, firings


def _by_arrival(facts: list, percepts, model: z3.ModelRef, enc: TheoryEncoding) -> list:
    """``facts`` with the facts of each percept that has arrival ranks
    (encode/fact_order.py) put, among their own places, in the model's order
    of (rank, position): the order in which the runtime then tries them."""
    for name in dict.fromkeys(n for n, _ in percepts.ranks):
        layout = enc.table.layouts[name]
        keyed = []
        if layout.mode == "instances":
            for pos, inst in enumerate(layout.instances):
                if true_in(model, percepts.present[(name, inst)]):
                    keyed.append((model.eval(percepts.rank(name, pos), model_completion=True).as_long(), pos, A.Compound(name, inst)))
        else:
            for pos, (flag, vals) in enumerate(percepts.slots[name]):
                if true_in(model, flag):
                    args = tuple(_support_value(model, v, enc) for v in vals)
                    keyed.append((model.eval(percepts.rank(name, pos), model_completion=True).as_long(), pos, A.Compound(name, args)))
        order: list = []
        for _, _, fact in sorted(keyed, key=lambda k: (k[0], k[1])):
            if not any(value_equal(fact, f) for f in order):
                order.append(fact)
        places = [k for k, f in enumerate(facts) if isinstance(f, A.Compound) and f.functor == name]
        if len(places) != len(order):
            raise InternalError(f"decoding the arrival order of {name}: {len(order)} facts for {len(places)} places")
        facts = list(facts)
        for k, fact in zip(places, order):
            facts[k] = fact
    return facts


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


def needs_clock(enc: TheoryEncoding) -> bool:
    """Whether a reachable rule uses min_time or a timed sequence."""
    return any(rule.min_time is not None or (rule.action is not None and rule.action.timed is not None)
               for inst in enc.instances for rule in inst.rules)


#: how many laps of the loop a clocked candidate unrolls at most
CLOCK_UNROLL = 2


def clocked_candidates(enc: TheoryEncoding, trace: LassoTrace, model_firings=None):
    """The decoded lasso with times: for each unrolling of the loop (up to
    CLOCK_UNROLL more laps, the loop starting at any copy) and each schedule, the trace with a time per state and
    for the return to the loop (the runtime computes each timeout as it goes).
    A schedule follows the model for its first m steps (of each next step's
    time, halfway to the next timeout, at it, or 1 later when none is due, the
    first at which the runtime fires the model's rules) and puts every later
    step at the next timeout; another puts every step halfway.  A schedule the
    runtime cannot follow (an error evaluating a state) gives none."""
    from ..runtime.evaluate import evaluate_call
    from ..runtime.store import BeliefStore

    sem = TraceSemantics(enc.theory, enc.task, trace)
    keys = {inst.text: inst.key for inst in enc.instances}
    n, l = len(trace.states), trace.loop_start
    fired = list(model_firings) if model_firings is not None and len(model_firings) == n else None
    seen: set = set()

    def evaluate(st, previous, now):
        return evaluate_call(enc.program, enc.task, BeliefStore(enc.program, st.percepts), sem.solver,
                             allow_incomplete=True, previous=previous, stop_at_errors=True, now=now)

    def model_says(ev, want) -> bool:
        return want is not None and sorted((value_key(f.call), f.rule) for f in ev.firings) == sorted((keys.get(c), j) for c, j in want)

    # the loop written out `laps` extra times, the lasso's loop starting at
    # one of its copies: the same infinite run, with longer laps
    unrolled = [(laps, start) for laps in range(CLOCK_UNROLL + 1) for start in range(laps, -1, -1)]
    for laps, start in unrolled:
        states = list(trace.states) + list(trace.states[l:]) * laps
        wants = (fired + fired[l:] * laps) if fired is not None else [None] * len(states)
        loop = l + start * (n - l)
        path = states + [states[loop]]
        wants = wants + [wants[loop]]
        for policy in [("follow", m) for m in range(len(path), -1, -1)] + [("halfway", 0)]:
            times, previous, now = [], None, Fraction(0)
            try:
                for i, st in enumerate(path):
                    if i > 0:
                        due = previous.next_timeout
                        gaps = [Fraction(1)] if due is None else [(due - now) / 2, due - now]
                        if policy[0] == "halfway":
                            gaps = gaps[:1]
                        elif i >= policy[1]:
                            gaps = gaps[-1:]
                        chosen = None
                        for gap in gaps:
                            ev = evaluate(st, previous, now + gap)
                            chosen = (gap, ev)
                            if model_says(ev, wants[i]):
                                break
                        now = now + chosen[0]
                        ev = chosen[1]
                    else:
                        ev = evaluate(st, None, now)
                    times.append(now)
                    previous = ev
            except (RuntimeEvalError, UnsupportedError, InputError):
                continue
            if (laps, start, tuple(times)) in seen:
                continue
            seen.add((laps, start, tuple(times)))
            timed = tuple(dataclasses.replace(st, time=t) for st, t in zip(states, times))
            yield LassoTrace(timed, loop, times[-1])


def confirm(enc: TheoryEncoding, decoded: DecodedLasso, prop: Optional[L.Formula]) -> Confirmation:
    if needs_clock(enc) and all(st.time is None for st in decoded.trace.states):
        last = Confirmation(False, ["no schedule of times makes the trace a run of the runtime's clock"], True)
        for trace in clocked_candidates(enc, decoded.trace, decoded.model_firings):
            candidate = DecodedLasso(trace, decoded.rigid, decoded.model_firings)
            try:
                check = _confirm(enc, candidate, prop, compare_firings=False)
            except (UnsupportedError, RuntimeEvalError) as exc:
                check = Confirmation(False, [f"the runtime fails on the trace with times: {exc}"], True)
            if check.ok:
                decoded.trace = trace  # the counterexample carries its times
                return check
            last = Confirmation(False, check.problems, True)
        return last
    try:
        return _confirm(enc, decoded, prop)
    except UnsupportedError as exc:
        # the runtime cannot replay it (a timed sequence, min_time): not confirmed
        return Confirmation(False, [f"the runtime cannot replay the trace: {exc.message}"], True)
    except RuntimeEvalError as exc:
        # the program fails on it (a function with no applicable rule, ...):
        # not a run, so not a counterexample
        return Confirmation(False, [f"the runtime fails on the trace: {exc}"], True)


def _confirm(enc: TheoryEncoding, decoded: DecodedLasso, prop: Optional[L.Formula], compare_firings: bool = True) -> Confirmation:
    # a counterexample to G ¬raises(C) is a run that stops: it is compared with
    # the model up to the state where the runtime stops, and from there the
    # robot is read as stopped (no actions) by the assumptions, which must hold
    stops = prop is not None and any(isinstance(g, L.Raises) for g in L.subformulas(prop))
    sem = TraceSemantics(enc.theory, enc.task, decoded.trace, stop_at_errors=stops)
    problems: list[str] = []
    mismatch = False
    keys = {inst.text: inst.key for inst in enc.instances}
    for i, fired in enumerate(decoded.model_firings if compare_firings else ()):
        ev = sem.evaluation(i)
        if ev.error is not None:
            break
        ref = [(print_term(f.call), f.rule) for f in ev.firings]
        # the model lists the active rules by call instance, the runtime down its chain
        if sorted((value_key(f.call), f.rule) for f in ev.firings) != sorted((keys[c], j) for c, j in fired):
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


def pin_trace(enc: TheoryEncoding, trace: LassoTrace) -> list[z3.BoolRef]:
    """Constraints that fix symbolic states 0..n−1 to the explicit states of
    ``trace``: the environment before and after, the percept facts, and, where
    a rule has several possible actions, the one the runtime chooses (its
    first inferable instance in the order the facts arrived).  With them and
    the Action formula every ``do`` and ``active`` of the encoding is
    determined, so each assumption's encoding can be compared with the
    reference semantics on this trace (the differential tests do), and a
    logged run can be checked against a theory's assumptions.

    A percept with a num or int argument is pinned through its fact slots; a
    store with more such facts than slots cannot be represented and raises
    :class:`~tr_proofs.diagnostics.UnsupportedError`."""
    sem = TraceSemantics(enc.theory, enc.task, trace)
    out: list[z3.BoolRef] = []
    for i, ts in enumerate(trace.states):
        st = enc.state(i)
        for name, var in enc.theory.env.items():
            out.append(st.env[name] == enc.sorts.const(ts.env[name], var.type))
            out.append(st.post[name] == enc.sorts.const(ts.post[name], var.type))
        facts = list(ts.percepts)
        for (name, inst), present in st.percepts.present.items():
            fact = A.Compound(name, inst)
            place = next((k for k, f in enumerate(facts) if value_equal(fact, f)), None)
            out.append(present == z3.BoolVal(place is not None))
            if place is not None:
                # its arrival rank is its place in the store (encode/fact_order.py)
                out.append(st.percepts.rank(name, enc.table.position(name, inst)) == place)
        known = {name for name, _ in st.percepts.present}
        for f in facts:
            fname = f.functor if isinstance(f, A.Compound) else getattr(f, "name", None)
            if fname in known and not any(value_equal(A.Compound(n, inst), f) for (n, inst) in st.percepts.present):
                raise UnsupportedError(f"the fact {print_term(f)}, which the encoding does not represent (an unnamed value?)", None)
        for name, rows in st.percepts.slots.items():
            mine = [f for f in facts if isinstance(f, A.Compound) and f.functor == name]
            if len(mine) > len(rows):
                raise UnsupportedError(f"{len(mine)} facts of {name} in one store, with {len(rows)} fact slots", None)
            for s, (flag, vals) in enumerate(rows):
                if s < len(mine):
                    out.append(flag)
                    out.append(st.percepts.rank(name, s) == s)  # slot s holds the s-th to arrive
                    for v, a in zip(vals, mine[s].args):
                        out.append(v.expr == enc.sorts.const(a, v.type))
                else:
                    out.append(z3.Not(flag))
        ev = sem.evaluation(i)
        for n, firing in enumerate(ev.firings):
            key = (value_key(firing.call), firing.rule)
            choices = st.choices.get(key)
            if not choices or all(ch.sel is None for ch in choices):
                continue
            nxt = ev.firings[n + 1].call if n + 1 < len(ev.firings) else ev.stuck_call
            options = []
            for ch in choices:
                if ch.outcome.is_call:
                    if nxt is not None and ch.outcome.child is not None and ch.outcome.child.key == value_key(nxt):
                        options.append(ch.sel)
                elif nxt is None:
                    same = _same_actions(enc, ch.outcome.items, ev.actions)
                    if same is not None:
                        options.append(z3.And(ch.sel, same))
            if not options:
                raise InternalError(f"state {i}: no outcome of rule {firing.rule} of {key[0]} is the runtime's")
            out.append(z3.Or(*options))
    return out


def _same_actions(enc: TheoryEncoding, items, actions) -> Optional[z3.BoolRef]:
    """A constraint that the outcome's items are exactly the runtime's actions
    (None when they cannot be: another functor or number of items)."""
    if len(items) != len(actions):
        return None
    parts = []
    remaining = list(actions)
    for item in items:
        fn = item.functor if isinstance(item, SymbolicItem) else A.call_key(item)[0]
        args = item.args if isinstance(item, SymbolicItem) else A.head_args(item)
        match = next((a for a in remaining if A.call_key(a)[0] == fn and len(A.head_args(a)) == len(args)), None)
        if match is None:
            return None
        remaining.remove(match)
        for x, y in zip(args, A.head_args(match)):
            if isinstance(x, ZVal):
                parts.append(x.expr == enc.sorts.const(y, x.type))
            elif not value_equal(x, y):
                return None
    return z3.And(*parts) if parts else z3.BoolVal(True)
