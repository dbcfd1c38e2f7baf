"""Procedure call evaluation: from a ground task call down to the primitive
action tuple (DESIGN.md, Semantics: procedure call evaluation).

For a ground call C = p(a1..ak), the rules of p are instantiated with the
arguments; the *active rule* of C is the first rule whose guard has a solution
θ (the first inferable instance, in Prolog order):

    do C    bel Gi θ    ¬∃θ'. bel Gj θ'  for all j < i
    ----------------------------------------------------- (Action)
                          do Ai θ

If Ai θ is a procedure call, evaluation continues in it; otherwise it is a
tuple of primitive actions (possibly ``()``).  The ``do`` facts are exactly the
task call, every call on the chain, and the primitive actions of the last
fired rule (the closed world of ``do``).

A call whose guards all fail is an incompleteness: a
:class:`~tr_proofs.diagnostics.RuntimeEvalError` naming the call and showing the
belief store, or, with ``allow_incomplete=True``, an :class:`Evaluation` with
``complete=False`` whose ``do`` facts are the task and the chain down to that
call.

Across re-evaluations (``previous``), a rule fired with ``commit_while`` or
``or_while`` may stay the active rule, as the manual's Semantics of TeleoR
Procedures defines:

* ``G commit_while C``: the rule, with the same bindings, is continued while
  C has a solution, even if an earlier guard has become true;
* ``G or_while O`` (and the older ``while``): the rule, with the same bindings,
  is continued while G or O has a solution, unless an earlier rule can fire.

``min_time`` and timed action sequences need a clock: evaluated with the
time of the evaluation (``now``, a number), the runtime records when each rule
of the chain was first fired (:attr:`Firing.fired_at`: kept while the same rule
of the same call is chosen again with the same bindings, the time of this
evaluation otherwise) and, as the manual's Semantics of TeleoR Procedures
defines:

* ``min_time D`` is a test that holds while ``now − fired_at < D``: a
  ``commit_while C min_time D`` rule is continued while C has a solution or
  the test holds, an ``or_while O min_time D`` rule while G, O or the test
  holds (unless an earlier rule can fire);
* the current action of a timed sequence ``[a1:d1, ..., an:dn]`` is the ai
  with ``d1 + ... + d(i−1) <= e < d1 + ... + di`` for the elapsed time
  ``e = now − fired_at`` taken modulo ``d1 + ... + dn`` (the sequence repeats);
  without ``dn`` the last action persists once reached.

:attr:`Evaluation.next_timeout` is the earliest time after ``now`` at which one
of these tests or the current element changes: the agent re-evaluates then
(a run has a step at that time at the latest).  Without ``now`` (a trace with
no times) a rule using either raises
:class:`~tr_proofs.diagnostics.UnsupportedError` when it fires, as do ``++``
QuLog actions (effects the runtime does not model) always.

>>> from tr_proofs.syntax.parser import parse_program, parse_term
>>> from tr_proofs.program.model import build_program
>>> from tr_proofs.diagnostics import DiagnosticSink
>>> prog = build_program([parse_program(
...     "percept seen(int)\\ndurative go(int)\\n"
...     "seek() { seen(0) ~> ()\\n seen(N) ~> step(N) }\\nstep(N) { true ~> go(N) }")], DiagnosticSink())
>>> ev = evaluate_call(prog, parse_term("seek()"), BeliefStore(prog, [parse_term("seen(2)")]))
>>> ev.chain, [print_term(a) for a in ev.actions]
('seek()#2 > step(2)#1', ['go(2)'])
>>> sorted(print_term(t) for t in ev.do_facts)
['go(2)', 'seek()', 'step(2)']
"""

from __future__ import annotations

from dataclasses import field
from fractions import Fraction
from typing import Optional

from ..diagnostics import InputError, RuntimeEvalError, UnsupportedError
from ..lang import ast as A
from ..lang.classcode import dataclass
from ..program.check import primitive_action_signature
from ..program.model import Program
from ..lang.printer import print_term
from .solve import Solver, node_text
from .store import BeliefStore
from .terms import Bindings, is_ground, resolve, term_key, unify
from .types import value_has_type

DEFAULT_CHAIN_LIMIT = 500


@dataclass(frozen=True)
class Firing:
    """One link of the chain: ``call``'s active rule is number ``rule``
    (1-based) with ``bindings`` (the procedure's parameters and the guard's
    variables).  ``held`` is ``"commit_while"`` or ``"or_while"`` when the rule
    stayed active because of its while condition rather than being chosen
    afresh."""

    call: A.Term
    rule: int
    bindings: dict = field(default_factory=dict)
    held: Optional[str] = None
    fired_at: Optional[Fraction] = None  # when this rule, with these bindings, was first fired (None: no clock)
    # what the clock means to the rule now: the time since it was first fired,
    # capped at its min_time once that expired, and its timed sequence's
    # elapsed time modulo the sequence's period (capped where the last action
    # persists); two evaluations with the same rules, bindings and phases
    # behave the same from then on
    phase: Optional[tuple] = field(default=None, compare=False)

    def __str__(self) -> str:
        return f"{print_term(self.call)}#{self.rule}"


@dataclass(frozen=True)
class Evaluation:
    """The result of evaluating a task call against one belief store."""

    firings: tuple[Firing, ...]
    actions: tuple[A.Term, ...]
    complete: bool
    stuck_call: Optional[A.Term]
    do_facts: frozenset
    error: Optional[str] = None  # with stop_at_errors: why the run stopped at stuck_call
    now: Optional[Fraction] = None  # the time of this evaluation (None: no clock)
    next_timeout: Optional[Fraction] = None  # the earliest later time at which a min_time or timed sequence changes

    @property
    def calls(self) -> tuple[A.Term, ...]:
        """The calls that are executing: the task, its chain, and the stuck
        call if there is one."""
        calls = tuple(f.call for f in self.firings)
        return calls + ((self.stuck_call,) if self.stuck_call is not None else ())

    @property
    def chain(self) -> str:
        """``get_close_to(bottle)#3 > approach_until(near, bottle, 4.5, 0.5)#3``;
        an incomplete evaluation ends with the stuck call marked ``#none``."""
        parts = [str(f) for f in self.firings]
        if self.stuck_call is not None:
            parts.append(f"{print_term(self.stuck_call)}#none")
        return " > ".join(parts)

    def active_rule(self, call: A.Term) -> Optional[int]:
        """The active rule of ``call`` (compared by value), or None if the call
        is not executing or has no active rule."""
        key = term_key(call)
        for f in self.firings:
            if term_key(f.call) == key:
                return f.rule
        return None

    def does(self, action: A.Term) -> bool:
        key = term_key(action)
        return any(term_key(t) == key for t in self.do_facts)

    def firing(self, call: A.Term) -> Optional[Firing]:
        key = term_key(call)
        for f in self.firings:
            if term_key(f.call) == key:
                return f
        return None


def evaluate_call(
    program: Program,
    call: A.Term,
    store: BeliefStore,
    solver: Optional[Solver] = None,
    *,
    allow_incomplete: bool = False,
    previous: Optional[Evaluation] = None,
    chain_limit: int = DEFAULT_CHAIN_LIMIT,
    stop_at_errors: bool = False,
    now=None,
) -> Evaluation:
    """Evaluate the ground task ``call`` against ``store`` (see the module
    docstring).  ``previous`` is the evaluation of the step before, for
    ``commit_while``/``or_while``; without it every call chooses its active
    rule afresh, which is the pinned semantics of one belief store.
    ``stop_at_errors``: a run-time error while evaluating a call's rules gives
    an incomplete evaluation stopped at that call, with the error, instead of
    raising (the robot has stopped: the chain down to the call, no actions).
    ``now``: the time of this evaluation (a number, later than that of
    ``previous``), for ``min_time`` and timed sequences; None refuses them."""
    solver = solver or Solver(program)
    now = _time_value(now)
    if now is not None and previous is not None and previous.now is not None and not now > previous.now:
        raise InputError.at(None, f"time {time_text(now)} is not after the previous evaluation's time {time_text(previous.now)}: times strictly increase")
    timeouts: list[Fraction] = []
    task = _check_call(program, call, solver, store, "task", InputError.at)
    firings: list[Firing] = []
    seen: dict[tuple, int] = {}
    current = task
    while True:
        key = term_key(current)
        if key in seen:
            cycle = " > ".join(str(f) for f in firings[seen[key]:]) + f" > {print_term(current)}"
            raise RuntimeEvalError(
                f"call cycle: {print_term(current)} calls itself with the same arguments while it is evaluated ({cycle})",
                current.span,
            )
        if len(firings) >= chain_limit:
            raise RuntimeEvalError(
                f"the call chain from {print_term(task)} is deeper than {chain_limit} calls (runaway recursion?)", current.span
            )
        seen[key] = len(firings)
        info = program.procedures[A.call_key(current)[0]]
        try:
            chosen = _active_rule(program, info, current, store, solver, previous, now)
        except RuntimeEvalError as exc:
            # the run stops while evaluating the rules of this call
            if exc.evaluating is None:
                exc.evaluating = current
            if stop_at_errors:
                calls = [f.call for f in firings] + [current]
                return Evaluation(tuple(firings), (), False, current, frozenset(calls), error=str(exc), now=now,
                                  next_timeout=min(timeouts, default=None))
            raise
        if chosen is None:
            if allow_incomplete:
                calls = [f.call for f in firings] + [current]
                return Evaluation(tuple(firings), (), False, current, frozenset(calls), now=now,
                                  next_timeout=min(timeouts, default=None))
            raise _no_fireable_rule(info, current, store, firings)
        index, bindings, held = chosen
        rule = info.rules[index - 1]
        _reject_unmodelled(rule, index, current, now)
        before = previous.firing(current) if previous is not None else None
        fired_at = None
        if now is not None:
            fired_at = before.fired_at if _continued(before, index, bindings) and before.fired_at is not None else now
        action = rule.action
        phase = None
        if now is not None:
            phase = (None, None)
            if action is not None and action.timed is not None:
                element, boundary, cycle = _timed_element(rule, index, current, bindings, store, solver, now - fired_at)
                if boundary is not None:
                    timeouts.append(fired_at + boundary)
                action = A.TelAction(items=(element,), span=action.span)
                phase = (None, cycle)
            if rule.min_time is not None:
                duration = _duration(rule.min_time, f"the min_time of rule {index} of {print_term(current)}", store, bindings, solver)
                if fired_at + duration > now:
                    timeouts.append(fired_at + duration)
                # capped once expired only when D cannot change with the store (a number, or a bound variable)
                phase = (min(now - fired_at, duration) if _fixed(rule.min_time) else now - fired_at, phase[1])
        firings.append(Firing(current, index, bindings, held, fired_at, phase))
        items = _instantiate_action(program, rule, index, current, bindings, store, solver, action)
        if len(items) == 1 and A.call_key(items[0])[0] in program.procedures:
            current = _check_call(program, items[0], solver, store, f"call in rule {index} of {print_term(current)}")
            continue
        calls = [f.call for f in firings]
        return Evaluation(tuple(firings), items, True, None, frozenset(calls) | frozenset(items), now=now,
                          next_timeout=min(timeouts, default=None))


# ------------------------------------------------------------- active rule


def call_bindings(proc: A.Procedure, call: A.Term) -> Optional[dict[str, A.Term]]:
    """The procedure's parameters bound to the call's arguments, or None when
    the call does not match the head."""
    args = A.head_args(call)
    if len(args) != len(proc.params):
        return None
    if all(isinstance(p, A.Var) and not p.anonymous for p in proc.params) and len({p.name for p in proc.params}) == len(proc.params):
        return {p.name: a for p, a in zip(proc.params, args)}
    b = Bindings()
    for p, a in zip(proc.params, args):
        if not unify(p, a, b):
            return None
    names = [n for p in proc.params for n in A.term_vars(p)]
    return {n: resolve(A.Var(n), b) for n in dict.fromkeys(names)}


def _active_rule(program, info, call, store, solver, previous, now=None) -> Optional[tuple[int, dict, Optional[str]]]:
    proc = info.definition
    params = call_bindings(proc, call)
    if params is None:
        raise RuntimeEvalError(f"{print_term(call)} does not match the head of procedure {proc.name}", call.span)
    rules = proc.rules
    start = 0
    before = previous.firing(call) if previous is not None else None
    if before is not None and 1 <= before.rule <= len(rules):
        rule = rules[before.rule - 1]
        kind = rule.while_kind
        theta = before.bindings
        # min_time D: a test that holds while D has not expired since the rule was first fired
        unexpired = (rule.min_time is not None and now is not None and before.fired_at is not None
                     and now - before.fired_at < _duration(rule.min_time, f"the min_time of rule {before.rule} of {print_term(call)}",
                                                           store, theta, solver))
        if kind == "commit_while" and (rule.while_cond is not None or rule.min_time is not None):
            if unexpired or (rule.while_cond is not None and solver.first(rule.while_cond, store, theta) is not None):
                return before.rule, theta, "commit_while"
        elif kind in ("or_while", "while"):
            for i, earlier in enumerate(rules[: before.rule - 1], start=1):
                solution = solver.first(earlier.guard, store, params)
                if solution is not None:
                    return i, solution, None
            still = unexpired or solver.first(rule.guard, store, theta) is not None
            if not still and rule.while_cond is not None:
                still = solver.first(rule.while_cond, store, theta) is not None
            if still:
                return before.rule, theta, "or_while"
            start = before.rule - 1  # the earlier rules were just found not to fire
    for i in range(start, len(rules)):
        solution = solver.first(rules[i].guard, store, params)
        if solution is not None:
            return i + 1, solution, None
    return None


def _reject_unmodelled(rule: A.TelRule, index: int, call: A.Term, now=None) -> None:
    where = f"rule {index} of {print_term(call)}"
    if rule.min_time is not None and now is None:
        raise UnsupportedError("min_time", rule.min_time.span or rule.span, f"{where} needs a clock, which percept batches do not carry")
    if rule.action is not None and rule.action.timed is not None and now is None:
        raise UnsupportedError(
            "timed action sequence", rule.action.span or rule.span, f"{where} needs a clock, which percept batches do not carry"
        )
    if rule.pp:
        span = getattr(rule.pp[0], "span", None) or rule.span
        raise UnsupportedError(
            "QuLog actions after ++ or ~+>", span, f"{where} updates beliefs or sends messages, which the runtime does not model"
        )


# -------------------------------------------------------------- the action


def _instantiate_action(program, rule, index, call, bindings, store, solver, action=None) -> tuple[A.Term, ...]:
    where = f"rule {index} of {print_term(call)}" + (f" (line {rule.span.line})" if rule.span is not None else "")
    items: list[A.Term] = []
    action = rule.action if action is None else action
    for item in (action.items if action is not None else ()):
        value = solver.evaluate(item, store, bindings)
        if not is_ground(value):
            unbound = sorted(set(n.split("#", 1)[0] for n in A.term_vars(value))) or ["_"]
            raise RuntimeEvalError(
                f"{where}: its action {node_text(item)} is not ground: "
                f"{', '.join(unbound)} {'is' if len(unbound) == 1 else 'are'} not bound by the guard",
                item.span or rule.span,
            )
        if isinstance(value, A.Atom):
            value = A.Compound(value.name, (), span=value.span)
        if not isinstance(value, A.Compound):
            raise RuntimeEvalError(f"{where}: {print_term(value)} is not an action", item.span or rule.span)
        items.append(value)
    procedures = [t for t in items if t.functor in program.procedures]
    if procedures and len(items) > 1:
        raise RuntimeEvalError(
            f"{where}: the procedure call {print_term(procedures[0])} must be the only action of its rule", rule.span
        )
    if procedures:
        return tuple(items)
    seen: dict[tuple[str, int], A.Term] = {}
    for t in items:
        sig = primitive_action_signature(program, t.functor)
        if sig is None:
            raise RuntimeEvalError(f"{where}: {t.functor} is neither a procedure nor a declared primitive action", t.span or rule.span)
        if sig.arity != len(t.args):
            raise RuntimeEvalError(f"{where}: action {t.functor} takes {sig.arity} arguments, not {len(t.args)}", t.span or rule.span)
        key = (t.functor, len(t.args))
        if key in seen:
            raise RuntimeEvalError(
                f"{where}: its action tuple holds {t.functor} twice ({print_term(seen[key])} and {print_term(t)})",
                rule.action.span if rule.action is not None else rule.span,
            )
        seen[key] = t
    return tuple(items)


# ------------------------------------------------------------------ the clock


def _time_value(t) -> Optional[Fraction]:
    """A time as an exact number (int, Fraction, a float's exact value, or a
    number term); None stays None."""
    if t is None:
        return None
    if isinstance(t, A.Num):
        t = t.value
    if isinstance(t, bool) or not isinstance(t, (int, float, Fraction)):
        raise InputError.at(None, f"a time is a number, not {t!r}")
    return Fraction(t)


def time_text(t) -> str:
    """A time as percept files write it: ``2``, ``3/2``."""
    t = Fraction(t)
    return str(t.numerator) if t.denominator == 1 else f"{t.numerator}/{t.denominator}"


def _continued(before: Optional[Firing], index: int, bindings: dict) -> bool:
    """Whether the rule chosen now is the one fired before, with the same
    bindings (compared by value): the rule continues and keeps its first
    firing time; otherwise it is fired (or refired) now."""
    if before is None or before.rule != index or set(before.bindings) != set(bindings):
        return False
    return all(term_key(before.bindings[k]) == term_key(v) for k, v in bindings.items())


def _duration(term: A.Term, what: str, store, bindings: dict, solver) -> Fraction:
    value = solver.evaluate(term, store, bindings)
    if not isinstance(value, A.Num):
        raise RuntimeEvalError(f"{what} is {print_term(value)}, not a number", term.span)
    if value.value < 0:
        raise RuntimeEvalError(f"{what} is {print_term(value)}, a negative duration", term.span)
    return Fraction(value.value)


def _fixed(term: A.Term) -> bool:
    """A duration that no store can change: a number, or a variable (bound by
    the call or the guard, and compared with the bindings)."""
    return isinstance(term, (A.Num, A.Var)) or (isinstance(term, A.UnOp) and term.op == "-" and isinstance(term.arg, A.Num))


def _timed_element(rule: A.TelRule, index: int, call: A.Term, bindings: dict, store, solver, elapsed: Fraction):
    """The current action of the rule's timed sequence ``elapsed`` time after
    it was first fired, the elapsed time at which the current element ends
    (None when the last action persists), and the elapsed time as the future
    sees it (modulo the period; capped once the last action persists)."""
    seq = rule.action.timed
    where = f"rule {index} of {print_term(call)}"
    durations = []
    for k, (_, d) in enumerate(seq, start=1):
        if d is None:
            if k != len(seq):
                raise RuntimeEvalError(f"{where}: only the last action of a timed sequence may have no duration", rule.action.span)
            durations.append(None)
            continue
        value = _duration(d, f"the duration of action {k} of the timed sequence of {where}", store, bindings, solver)
        if value <= 0:
            raise RuntimeEvalError(f"{where}: the duration of action {k} of its timed sequence is {time_text(value)}, not positive", d.span)
        durations.append(value)
    offset = Fraction(0)
    if durations[-1] is not None:
        period = sum(durations)
        offset = (elapsed // period) * period
        cycle = elapsed - offset
    else:
        cycle = min(elapsed, sum(durations[:-1]))
    if not all(d is None or _fixed(d) for _, d in seq):
        cycle = elapsed  # durations that may change with the store: the exact elapsed time
    start = offset
    for (item, _), d in zip(seq, durations):
        if d is None or elapsed < start + d:
            return item, (None if d is None else start + d), cycle
        start += d
    raise RuntimeEvalError(f"{where}: no current action of its timed sequence", rule.action.span)  # unreachable: the period wraps


def check_task(program: Program, call: A.Term, solver: Optional[Solver] = None, store: Optional[BeliefStore] = None) -> A.Term:
    """The task call, evaluated and checked: a ground call of a defined
    procedure with the declared number and types of arguments.  Anything else
    is an :class:`~tr_proofs.diagnostics.InputError`."""
    solver = solver or Solver(program)
    return _check_call(program, call, solver, store or BeliefStore(program, ()), "task", InputError.at)


def _runtime_error(span, message: str) -> RuntimeEvalError:
    return RuntimeEvalError(message, span)


def _check_call(program: Program, call: A.Term, solver: Solver, store: BeliefStore, what: str, error=None) -> A.Term:
    """A call checked before it is evaluated; a bad task is bad input
    (``InputError``), a bad call made by a rule fails the run
    (``RuntimeEvalError``)."""
    error = error or _runtime_error
    if not isinstance(call, (A.Compound, A.Atom)):
        raise error(call.span, f"the {what} must be a procedure call such as get_close_to(bottle), not {node_text(call)}")
    name, arity = A.call_key(call)
    info = program.procedures.get(name)
    if info is None or info.definition is None:
        raise error(call.span, f"the {what} {name} is not a defined TeleoR procedure")
    if info.definition.arity != arity:
        expected = info.definition.arity
        raise error(call.span, f"the {what} {print_term(call)}: {name} takes {expected} argument{'s' if expected != 1 else ''}, not {arity}")
    value = solver.evaluate(call, store, {})
    if isinstance(value, A.Atom):
        value = A.Compound(value.name, (), span=call.span)
    if not is_ground(value):
        raise error(call.span, f"the {what} {print_term(call)} must be ground")
    if info.sig is not None:
        for arg, param in zip(A.head_args(value), info.sig.params):
            problem = value_has_type(program, arg, param.base_type)
            if problem:
                raise error(arg.span or call.span, f"the {what} {print_term(value)}: {problem}")
    return value


def _no_fireable_rule(info, call, store: BeliefStore, firings: list[Firing]) -> RuntimeEvalError:
    chain = " > ".join(str(f) for f in firings)
    detail = ["belief store:"] + ["    " + line for line in store.show().splitlines()]
    if chain:
        detail.append(f"called from: {chain}")
    span = info.definition.span if info.definition is not None else None
    return RuntimeEvalError(
        f"no rule of {print_term(call)} can fire: none of its {len(info.rules)} guards is inferable",
        span,
        "\n".join(detail),
    )
