"""The reference semantics: formulas and assumptions on explicit TeleoR lassos.

A :class:`LassoTrace` is a finite list of explicit TeleoR states (ε, percepts,
ε′) and a loop start l: the infinite trace visits states 0..n−1 and then
l..n−1 forever.  Each belief store β_i is computed by the runtime from the
percepts (:func:`tr_proofs.runtime.evaluate.evaluate_call`), which also gives
its ``do`` facts and active rules, exactly as DESIGN.md pins them.

This module is the oracle: the Z3 encoding is tested against it, and every
counterexample decoded from a model is checked again here before it is
reported.  It evaluates

* state formulas at a state (``bel`` by the runtime's solver, ``do`` against
  β's do facts, ``active`` against the firing chain, environment comparisons
  in ε or ε′);
* LTL over the state sequence (system assumptions, properties) and over the
  environment sequence ε_0 ε′_0 ε_1 ε′_1 … (physics assumptions), by
  :func:`tr_proofs.logic.ltl.holds`;
* the consistency of a trace: every sensor and action assertion at every
  state, the frame, ``init`` at state 0, and every system and physics
  assumption.

Quantified variables of infinite types range over the values that can make a
difference: the numbers of the trace and the formula, the midpoints between
them and one beyond each end (exact for formulas that compare a variable with
terms, which is all the language allows; arithmetic on a quantified variable
is refused here rather than approximated).
"""

from __future__ import annotations

import bisect
import itertools
from fractions import Fraction
from typing import Iterable, Optional

from ..diagnostics import InternalError, RuntimeEvalError, UnsupportedError
from ..lang import ast as A
from ..lang.classcode import dataclass
from ..lang.printer import print_term
from ..runtime.evaluate import evaluate_call
from ..runtime.solve import Solver
from ..runtime.store import BeliefStore
from ..runtime.terms import same_value, term_key
from ..lang import formula as L
from .ltl import Lasso, holds as ltl_holds
from .theory import Theory


@dataclass(frozen=True)
class TraceState:
    env: dict  # name -> Term, ε
    percepts: tuple[A.Term, ...]  # β's percepts in arrival order
    post: dict  # name -> Term, ε′
    time: Optional[Fraction] = None  # the state's time, for min_time and timed sequences (None: no clock)


@dataclass(frozen=True)
class LassoTrace:
    states: tuple[TraceState, ...]
    loop_start: int
    # with times: when the run comes back to the loop's first state (after the
    # last state's time); the loop then repeats shifted by loop_time − time(loop_start)
    loop_time: Optional[Fraction] = None

    def __post_init__(self):
        if not self.states:
            raise InternalError("a lasso needs at least one state")
        if not 0 <= self.loop_start < len(self.states):
            raise InternalError(f"loop start {self.loop_start} outside 0..{len(self.states) - 1}")

    @property
    def lasso(self) -> Lasso:
        return Lasso(len(self.states), self.loop_start)

    @property
    def env_lasso(self) -> Lasso:
        return Lasso(2 * len(self.states), 2 * self.loop_start)


def value_equal(a: A.Term, b: A.Term) -> bool:
    """Equality by value, as the runtime compares terms (3 = 3.0)."""
    return same_value(a, b)


@dataclass
class Violation:
    label: str
    where: str

    def __str__(self) -> str:
        return f"{self.label} fails {self.where}"


class TraceSemantics:
    """Formulas evaluated on one explicit lasso of one theory and task."""

    def __init__(self, theory: Theory, task: A.Term, trace: LassoTrace, *, stop_at_errors: bool = False):
        # stop_at_errors: a state where evaluating a call's rules raises is a
        # robot that has stopped there (the chain down to that call, no
        # actions), not a failure of the semantics
        self.stop_at_errors = stop_at_errors
        self.theory = theory
        self.program = theory.program
        self.task = task
        self.trace = trace
        self.solver = Solver(self.program)
        self._evals: dict[int, object] = {}
        self._numbers: Optional[list[Fraction]] = None

    # ------------------------------------------------------------- beliefs
    def evaluation(self, i: int):
        """β_i's evaluation by the runtime.  A program with commit_while or
        or_while rules keeps history: state i is evaluated after state i−1, as
        a run would (state 0 after nothing)."""
        ev = self._evals.get(i)
        if ev is None:
            previous = self.evaluation(i - 1) if (i > 0 and self.keeps_history) else None
            ev = self._evaluate(i, previous)
            self._evals[i] = ev
        return ev

    def _evaluate(self, i: int, previous):
        store = BeliefStore(self.program, self.trace.states[i].percepts)
        return evaluate_call(self.program, self.task, store, self.solver, allow_incomplete=True, previous=previous,
                             stop_at_errors=self.stop_at_errors, now=self.trace.states[i].time)

    @property
    def keeps_history(self) -> bool:
        # a timed sequence keeps history too: its current action depends on when its rule was first fired
        return any(rule.while_kind is not None or (rule.action is not None and rule.action.timed is not None)
                   for info in self.program.procedures.values() for rule in info.rules)

    def history_problem(self) -> Optional[str]:
        """For a program that keeps history, a lasso is a run only if the loop
        start evaluates the same after the last state as it did the first time."""
        if not self.keeps_history:
            return None
        n, l = len(self.trace.states), self.trace.loop_start
        if any(s.time is not None for s in self.trace.states):
            return self._timed_loop_problem()
        first = self.evaluation(l)
        again = self._evaluate(l, self.evaluation(n - 1))
        # what the next evaluation depends on (the rule fired and its bindings)
        # and what the state does; not why the rule fired (kept or chosen anew)
        # by value, as the runtime compares calls and actions (move(3) then move(3.0) continues)
        def shape(ev):
            return ([(term_key(f.call), f.rule, tuple(sorted((k, term_key(v)) for k, v in f.bindings.items()))) for f in ev.firings],
                    [term_key(a) for a in ev.actions])
        if shape(first) != shape(again):
            return (f"state {l + 1} is evaluated differently when the loop comes back to it after state {n} "
                    "(a rule kept active by commit_while or or_while): the lasso is not a run")
        return None

    def _timed_loop_problem(self) -> Optional[str]:
        """A lasso with times is a run of the runtime's clock when its times
        strictly increase, no step skips a timeout (the agent re-evaluates at
        each), and coming back to the loop's first state at ``loop_time``
        evaluates it as the first time up to the shift of time: the same
        firings, bindings and actions, each rule fired as long before.  The
        runtime reads time only through such differences, so the loop then
        repeats for ever, its times diverging."""
        states, n, l = self.trace.states, len(self.trace.states), self.trace.loop_start
        times = [s.time for s in states]
        back = self.trace.loop_time
        if any(t is None for t in times) or back is None:
            return "a lasso with times needs a time for every state and for the return to the loop"
        for i in range(1, n + 1):
            now = back if i == n else times[i]
            if not now > times[i - 1]:
                return f"the time of state {i + 1 if i < n else l + 1} is not after that of state {i}: times strictly increase"
            due = self.evaluation(i - 1).next_timeout
            if due is not None and now > due:
                return f"the run skips the timeout at time {due} after state {i}, where the agent re-evaluates"
        first = self.evaluation(l)
        store = BeliefStore(self.program, states[l].percepts)
        again = evaluate_call(self.program, self.task, store, self.solver, allow_incomplete=True, previous=self.evaluation(n - 1),
                              stop_at_errors=self.stop_at_errors, now=back)

        def shape(ev):
            return ([(term_key(f.call), f.rule, tuple(sorted((k, term_key(v)) for k, v in f.bindings.items())), f.phase)
                     for f in ev.firings], [term_key(a) for a in ev.actions],
                    None if ev.next_timeout is None else ev.next_timeout - ev.now)
        if shape(first) != shape(again):
            return (f"state {l + 1} is evaluated differently when the loop comes back to it at time {back} "
                    "(a rule kept by commit_while, or_while or min_time, or a timed sequence): the lasso is not a run")
        return None

    def raises(self, i: int, call: A.Term) -> bool:
        """The run stops with an error at β_i while evaluating the rules of ``call``."""
        try:
            ev = self.evaluation(i)
        except RuntimeEvalError as exc:
            return exc.evaluating is not None and value_equal(exc.evaluating, call)
        return ev.error is not None and value_equal(ev.stuck_call, call)

    def store(self, i: int):
        ev = self.evaluation(i)
        return BeliefStore(self.program, self.trace.states[i].percepts, ev.do_facts)

    # ------------------------------------------------------ state formulas
    def state_holds(self, f: L.Formula, i: int, env: Optional[dict] = None, *, post_env: bool = False) -> bool:
        env = env or {}
        st = self.trace.states[i]
        sh = lambda g, e=env: self.state_holds(g, i, e, post_env=post_env)  # noqa: E731
        if isinstance(f, L.BoolConst):
            return f.value
        if isinstance(f, L.Not):
            return not sh(f.arg)
        if isinstance(f, L.And):
            return sh(f.left) and sh(f.right)
        if isinstance(f, L.Or):
            return sh(f.left) or sh(f.right)
        if isinstance(f, (L.Implies, L.Entails)):
            return (not sh(f.left)) or sh(f.right)
        if isinstance(f, L.Iff):
            return sh(f.left) == sh(f.right)
        if isinstance(f, L.Prop):
            table = st.post if (f.primed or post_env) else st.env
            return _truth(table[f.name], f.name)
        if isinstance(f, L.Compare):
            return self._compare(f, lambda ref: (st.post if (ref.primed or post_env) else st.env)[ref.name], env)
        if isinstance(f, L.Bel):
            return self.solver.first(f.query, self.store(i), dict(env)) is not None
        if isinstance(f, L.Do):
            return any(match(f.action, fact, env) for fact in self.evaluation(i).do_facts) if not _empty(f.action) else not self.evaluation(i).actions
        if isinstance(f, L.Active):
            call = _ground_call(f.call, env, f)
            return any(value_equal(fi.call, call) and fi.rule == f.rule for fi in self.evaluation(i).firings)
        if isinstance(f, L.Raises):
            return self.raises(i, _ground_call(f.call, env, f))
        if isinstance(f, (L.Forall, L.Exists)):
            return self._quantified(f, env, lambda body, e: self.state_holds(body, i, e, post_env=post_env))
        raise InternalError(f"{type(f).__name__} is not a state formula")

    def env_holds(self, f: L.Formula, position: int, env: Optional[dict] = None) -> bool:
        env = env or {}
        st = self.trace.states[position // 2]
        table = st.env if position % 2 == 0 else st.post
        eh = lambda g, e=env: self.env_holds(g, position, e)  # noqa: E731
        if isinstance(f, L.BoolConst):
            return f.value
        if isinstance(f, L.Not):
            return not eh(f.arg)
        if isinstance(f, L.And):
            return eh(f.left) and eh(f.right)
        if isinstance(f, L.Or):
            return eh(f.left) or eh(f.right)
        if isinstance(f, L.Implies):
            return (not eh(f.left)) or eh(f.right)
        if isinstance(f, L.Iff):
            return eh(f.left) == eh(f.right)
        if isinstance(f, L.Prop):
            return _truth(table[f.name], f.name)
        if isinstance(f, L.Compare):
            return self._compare(f, lambda ref: table[ref.name], env)
        if isinstance(f, (L.Forall, L.Exists)):
            return self._quantified(f, env, lambda body, e: self.env_holds(body, position, e))
        raise InternalError(f"{type(f).__name__} in an environment formula")

    # ---------------------------------------------------------------- LTL
    def holds(self, f: L.Formula, env: Optional[dict] = None, *, over: str = "states") -> bool:
        """An LTL formula at position 0 of the state sequence (``over="states"``)
        or of the environment sequence (``over="env"``)."""
        env = env or {}
        if isinstance(f, (L.Forall, L.Exists)) and L.is_temporal(f.body):
            return self._quantified(f, env, lambda body, e: self.holds(body, e, over=over))
        if isinstance(f, L.Not) and _rigid_inside(f):
            return not self.holds(f.arg, env, over=over)
        if isinstance(f, (L.And, L.Or, L.Implies, L.Iff)) and _rigid_inside(f):
            a, b = self.holds(f.left, env, over=over), self.holds(f.right, env, over=over)
            return {L.And: a and b, L.Or: a or b, L.Implies: (not a) or b, L.Iff: a == b}[type(f)]
        if over == "states":
            return ltl_holds(f, self.trace.lasso, lambda leaf, i: self.state_holds(leaf, i, env))
        return ltl_holds(f, self.trace.env_lasso, lambda leaf, p: self.env_holds(leaf, p, env))

    # -------------------------------------------------------- consistency
    def violations(self) -> list[Violation]:
        """Every assumption (and the frame and init) that this trace violates."""
        out: list[Violation] = []
        n = len(self.trace.states)
        for a in self.theory.assumptions:
            if a.kind in ("sensor", "action"):
                for i in range(n):
                    if not self._assertion(a.formula, i, {}, a.kind):
                        out.append(Violation(a.tag, f"at state {i}"))
            elif a.kind == "system":
                if not self.holds(a.formula):
                    out.append(Violation(a.tag, "on the trace"))
            elif a.kind == "physics":
                if not self.holds(a.formula, over="env"):
                    out.append(Violation(a.tag, "on the environment sequence"))
        for i, st in enumerate(self.trace.states):
            for v in self.theory.env:
                if v not in self.theory.actuated and not value_equal(st.env[v], st.post[v]):
                    out.append(Violation("(frame)", f"at state {i} ({v} changes from ε to ε′ but is not actuated)"))
        for f in self.theory.init:
            if not self.state_holds(f, 0):
                out.append(Violation("(init)", "at state 0"))
        problem = self.history_problem()
        if problem:
            out.append(Violation("the loop", problem))
        return out

    def _assertion(self, f: L.Formula, i: int, env: dict, kind: str) -> bool:
        if isinstance(f, L.Forall):
            return self._quantified(f, env, lambda body, e: self._assertion(body, i, e, kind))
        if not isinstance(f, L.Entails):
            raise InternalError("an assertion without |-")
        if not self.state_holds(f.left, i, env):
            return True
        return self.state_holds(f.right, i, env, post_env=(kind == "action"))

    # ----------------------------------------------------------- helpers
    def _quantified(self, f, env: dict, body_fn) -> bool:
        """∀/∃ over the candidates of each variable, one of each class of
        candidates the body cannot tell apart (:meth:`_representatives`): the
        same truth value as the whole product, without enumerating it."""
        want_all = isinstance(f, L.Forall)
        ranges = [(v.name, self._representatives(v.name, self._candidates(v, f), f.body)) for v in f.vars]

        def envs():
            for values in itertools.product(*(cands for _, cands in ranges)):
                e = dict(env)
                for (name, _), val in zip(ranges, values):
                    e[name] = val
                yield e

        results = (body_fn(f.body, e) for e in envs())
        return all(results) if want_all else any(results)

    def _representatives(self, name: str, cands: list[A.Term], body: L.Formula) -> list[A.Term]:
        """The first candidate of each class that ``body`` cannot distinguish.

        A variable the body does not mention needs one value (a product over
        unused variables is the same answer many times).  A number variable
        that the body only compares, as a whole side, with environment
        variables, numbers and constants, gives the same truth to any two
        values in the same place among the numbers it is compared with (equal
        to the same one, or strictly between the same two): the numbers are
        the constants and every value those environment variables take on
        the trace.  Anything else (a ``bel``, ``do``, ``active`` or ``raises``
        mentioning it, a comparison with another variable, a quantifier
        binding the same name) keeps every candidate."""
        if not cands or name not in L.variable_names(body):
            return cands[:1]
        if not all(isinstance(c, A.Num) for c in cands):
            return cands
        points = self._compared_numbers(name, body)
        if points is None:
            return cands
        ordered = sorted(points)
        seen: set = set()
        out: list[A.Term] = []
        for c in cands:
            k = bisect.bisect_left(ordered, c.value)
            key = (k, k < len(ordered) and ordered[k] == c.value)
            if key not in seen:
                seen.add(key)
                out.append(c)
        return out

    def _compared_numbers(self, name: str, body: L.Formula) -> Optional[set[Fraction]]:
        """The numbers ``body`` compares the variable ``name`` with, when that is
        all it does with it; None otherwise."""
        points: set[Fraction] = set()
        refs: set[str] = set()
        for g in L.subformulas(body):
            if isinstance(g, L.Compare):
                for side, other in ((g.left, g.right), (g.right, g.left)):
                    if isinstance(side, A.Var) and side.name == name:
                        if isinstance(other, L.EnvRef):
                            refs.add(other.name)
                        elif isinstance(other, A.Num):
                            points.add(other.value)
                        elif not isinstance(other, (A.Atom, A.Str)) and other != side:
                            return None
                    elif name in L.variable_names(side):
                        return None
            elif isinstance(g, (L.Forall, L.Exists)):
                if any(q.name == name for q in g.vars):
                    return None
            elif not L.children(g) and not isinstance(g, (L.Prop, L.BoolConst)) and name in L.variable_names(g):
                return None
        for st in self.trace.states:
            for table in (st.env, st.post):
                for ref in refs:
                    val = table.get(ref)
                    if isinstance(val, A.Num):
                        points.add(val.value)
        return points

    def _candidates(self, v: L.QVar, f: L.Formula) -> list[A.Term]:
        t = v.type
        name = t.name if isinstance(t, A.TypeName) else None
        if name == "bool":
            return [A.Atom("true"), A.Atom("false")]
        if name in ("num", "int", "nat"):
            _check_no_arithmetic(f, v.name)
            nums = self._all_numbers(f)
            cands = set(nums)
            for a, b in zip(nums, nums[1:]):
                cands.add((a + b) / 2)
            cands.add((nums[0] - 1) if nums else Fraction(0))
            cands.add((nums[-1] + 1) if nums else Fraction(1))
            out = sorted(cands)
            if name != "num":
                ints: set[Fraction] = set()
                for x in out:
                    lo = x.numerator // x.denominator
                    ints |= {Fraction(lo - 1), Fraction(lo), Fraction(lo + 1), Fraction(lo + 2)}
                out = sorted(x for x in ints if name != "nat" or x >= 0)
            return [A.Num(x, name != "num") for x in out]
        if name is not None:
            td = self.program.types.get(name)
            if td is not None and isinstance(td.body, A.EnumType):
                values = list(td.body.values)
                if td.body.open:
                    # the unnamed values the trace holds (an atom of a closed
                    # enumeration is not one), and one more
                    closed = {v for t in self.program.types.values() if isinstance(t.body, A.EnumType) and not t.body.open
                              for v in t.body.values}
                    values += [x for x in self._all_atoms() if x not in values and x not in closed]
                    values.append(A.Atom(f"{name}#unnamed"))
                return values
            if td is not None and isinstance(td.body, A.RangeType):
                return [A.Num.of(k) for k in range(td.body.low, td.body.high + 1)]
        raise UnsupportedError(f"quantifying over type {name} in the reference semantics", v.span)

    def _all_numbers(self, f: L.Formula) -> list[Fraction]:
        if self._numbers is None:
            found: set[Fraction] = set()
            for i, st in enumerate(self.trace.states):
                for table in (st.env, st.post):
                    for val in table.values():
                        _numbers_in(val, found)
                for p in st.percepts:
                    _numbers_in(p, found)
                for fact in self.evaluation(i).do_facts:
                    _numbers_in(fact, found)
            for a in self.theory.assumptions:
                _formula_numbers(a.formula, found)
            self._numbers = sorted(found)
        extra: set[Fraction] = set()
        _formula_numbers(f, extra)
        return sorted(set(self._numbers) | extra)

    def _all_atoms(self) -> list[A.Atom]:
        """Every atom of the trace: percepts, environment values, do facts."""
        out: list[A.Atom] = []
        for i, st in enumerate(self.trace.states):
            terms = list(st.percepts) + list(st.env.values()) + list(st.post.values()) + list(self.evaluation(i).do_facts)
            for t in terms:
                for a in _atoms_in(t):
                    if a not in out:
                        out.append(a)
        return out

    def _compare(self, f: L.Compare, ref_fn, env: dict) -> bool:
        """A comparison with a division by zero on either side is false, whatever
        its operator (docs/language.md); the encoding says the same."""
        try:
            lv, rv = self._value(f.left, ref_fn, env), self._value(f.right, ref_fn, env)
        except _DivisionByZero:
            return False
        if f.op == "=":
            return value_equal(lv, rv)
        if f.op == "\\=":
            return not value_equal(lv, rv)
        if not (isinstance(lv, A.Num) and isinstance(rv, A.Num)):
            raise InternalError(f"{f.op} on {print_term(lv)} and {print_term(rv)}")
        a, b = lv.value, rv.value
        return {"<": a < b, ">": a > b, "=<": a <= b, ">=": a >= b}[f.op]

    def _value(self, t: A.Term, ref_fn, env: dict) -> A.Term:
        if isinstance(t, L.EnvRef):
            return ref_fn(t)
        if isinstance(t, A.Var):
            if t.name not in env:
                raise InternalError(f"unbound formula variable {t.name}")
            return env[t.name]
        if isinstance(t, (A.Num, A.Atom, A.Str)):
            return t
        if isinstance(t, A.BinOp):
            a, b = self._value(t.left, ref_fn, env), self._value(t.right, ref_fn, env)
            if not (isinstance(a, A.Num) and isinstance(b, A.Num)):
                raise InternalError("arithmetic on non-numbers")
            x, y = a.value, b.value
            if t.op == "/" and y == 0:
                raise _DivisionByZero()
            return A.Num({"+": x + y, "-": x - y, "*": x * y, "/": x / y if y else Fraction(0)}[t.op], False)
        if isinstance(t, A.UnOp) and t.op == "-":
            a = self._value(t.arg, ref_fn, env)
            return A.Num(-a.value, a.is_int)
        raise UnsupportedError(f"the term {print_term(t)} in a formula", t.span)


class _DivisionByZero(Exception):
    """A term of a formula divides by zero: the comparison holding it is false."""


def match(pattern: A.Term, fact: A.Term, env: dict) -> bool:
    """Does the do fact match the pattern, with formula variables from ``env``?"""
    if isinstance(pattern, A.Var):
        if pattern.anonymous:
            return True
        if pattern.name in env:
            return value_equal(env[pattern.name], fact)
        return True
    if isinstance(pattern, A.Compound):
        if isinstance(fact, A.Atom):
            return not pattern.args and fact.name == pattern.functor
        return (isinstance(fact, A.Compound) and fact.functor == pattern.functor and len(fact.args) == len(pattern.args)
                and all(match(p, a, env) for p, a in zip(pattern.args, fact.args)))
    if isinstance(pattern, A.Atom) and isinstance(fact, A.Compound):
        # `do beep` names the 0-ary action beep(): a call is its name and arity
        return not fact.args and fact.functor == pattern.name
    # a list or tuple pattern: with the quantified variables' values put in
    names = set(A.term_vars(pattern))
    if names - set(env):
        raise UnsupportedError(f"the pattern {print_term(pattern)} in do, with an unbound variable inside", pattern.span)
    return value_equal(A.substitute_term(pattern, {n: env[n] for n in names}), fact)


def _ground_call(call: A.Term, env: dict, f: L.Formula) -> A.Term:
    """The call of ``active(C, j)`` or ``raises(C)`` with the quantified
    variables' values put in."""
    call = A.substitute_term(call, {n: env[n] for n in set(A.term_vars(call)) if n in env})
    if set(A.term_vars(call)):
        raise InternalError(f"unbound variable in the call {print_term(call)}")
    return call


def _empty(t: A.Term) -> bool:
    return isinstance(t, A.TupleTerm) and not t.items


def _truth(v: A.Term, name: str) -> bool:
    if isinstance(v, A.Atom) and v.name in ("true", "false"):
        return v.name == "true"
    raise InternalError(f"{name} has the non-boolean value {print_term(v)}")


def _rigid_inside(f: L.Formula) -> bool:
    return any(isinstance(g, (L.Forall, L.Exists)) and L.is_temporal(g.body) for g in L.subformulas(f))


def _numbers_in(t: A.Term, out: set) -> None:
    if isinstance(t, A.Num):
        out.add(t.value)
    elif isinstance(t, A.Compound):
        for a in t.args:
            _numbers_in(a, out)
    elif isinstance(t, (A.ListTerm, A.TupleTerm)):
        for a in t.items:
            _numbers_in(a, out)


def _atoms_in(t: A.Term) -> Iterable[A.Atom]:
    if isinstance(t, A.Atom):
        yield t
    elif isinstance(t, A.Compound):
        for a in t.args:
            yield from _atoms_in(a)


def _formula_numbers(f: L.Formula, out: set) -> None:
    for g in L.subformulas(f):
        if isinstance(g, L.Compare):
            _numbers_in_expr(g.left, out)
            _numbers_in_expr(g.right, out)
        elif isinstance(g, L.Do):
            _numbers_in(g.action, out)
        elif isinstance(g, L.Active):
            _numbers_in(g.call, out)


def _numbers_in_expr(t: A.Term, out: set) -> None:
    if isinstance(t, A.Num):
        out.add(t.value)
    elif isinstance(t, A.BinOp):
        _numbers_in_expr(t.left, out)
        _numbers_in_expr(t.right, out)
    elif isinstance(t, A.UnOp):
        _numbers_in_expr(t.arg, out)


def _check_no_arithmetic(f: L.Formula, name: str) -> None:
    for g in L.subformulas(f):
        if isinstance(g, L.Compare):
            for side in (g.left, g.right):
                if isinstance(side, (A.BinOp, A.UnOp)) and name in set(A.term_vars(side)):
                    raise UnsupportedError(f"arithmetic on the quantified variable {name}", g.span,
                                           "the reference semantics quantifies over the values of the trace; with arithmetic that is not exact")
