"""Symbolic TeleoR states (ε, β, ε′) and the formulas and assumptions over them.

:class:`TheoryEncoding` is built once per theory, task and property.  State i
has Z3 constants for the environment before (ε_i) and after (ε′_i) the step,
the percept facts of β_i, and the program's reading of β_i: ``do C`` for every
reachable call instance C, ``active(C, j)`` for its rules, and the choice of the
first inferable instance where a rule's action depends on it.  The constraints
that define the latter are the Action formula, labelled ``(Action)``: if C is
executing and rule j is its active rule with θ, then A_jθ is executing, and
nothing else is (the closed world of ``do``).

Everything a proof may rest on is a labelled constraint, so that the unsat core
names it: each assumption by its label, the frame as ``(frame)``, the Action
formula as ``(Action)``, ``init`` as ``(init)``.
"""

from __future__ import annotations

from dataclasses import field
from typing import Callable, Iterable, Optional

import z3

from ..diagnostics import InternalError, UnsupportedError
from ..lang import ast as A
from ..lang.classcode import dataclass
from ..lang.printer import print_term, print_type
from ..lang import formula as L
from ..logic.theory import Assumption, Theory
from ..solver import shown_unsat
from .percepts import PerceptTable, StatePercepts, _param_type_name
from .program import (MAX_INSTANCES, CallInstance, RuleOutcome, check_acyclic, RuleSchema, SurveySource, SymbolicItem, action_vars, instantiate_call,
                      held_solutions, outcome_key, reachable_instances, rule_outcomes, same_instance, value_key)
from .sorts import Sorts, num_val
from .symbolic import FALSE, TRUE, Evaluator, SVal, ZVal, conj, disj, neg, terms_equal

INIT = "(init)"
Env = dict  # rigid variable name -> SVal


@dataclass
class Template:
    """A possible ``do`` fact of a state: present iff ``cond``."""

    cond: z3.BoolRef
    functor: str
    args: tuple[SVal, ...]


@dataclass
class RuleChoice:
    """One possible outcome of rule j of C in one state."""

    outcome: RuleOutcome
    cond: z3.BoolRef  # the guard has a solution giving this outcome
    sel: Optional[z3.BoolRef]  # chosen (None when the rule has one outcome)
    solutions: list = field(default_factory=list)  # the guard solutions (Sol) giving it


@dataclass
class SymState:
    index: int
    env: dict[str, z3.ExprRef]
    post: dict[str, z3.ExprRef]
    percepts: StatePercepts
    do: dict[str, z3.BoolRef] = field(default_factory=dict)
    guard: dict[tuple[str, int], z3.BoolRef] = field(default_factory=dict)
    active: dict[tuple[str, int], z3.BoolRef] = field(default_factory=dict)
    choices: dict[tuple[str, int], list[RuleChoice]] = field(default_factory=dict)
    templates: list[Template] = field(default_factory=list)
    action_constraints: list[z3.BoolRef] = field(default_factory=list)
    held: dict[tuple[str, int], z3.BoolRef] = field(default_factory=dict)  # rules kept active (commit_while ...)
    raises: dict[str, z3.BoolRef] = field(default_factory=dict)  # C's evaluation may stop with an error
    typing: list[z3.BoolRef] = field(default_factory=list)


class TheoryEncoding:
    # the version of what the encoding means: a kernel context (and so a cached
    # verdict) of another version is another context
    VERSION = "tr-proofs-encoding-1"

    def __init__(self, theory: Theory, task: Optional[A.Term] = None, *, formulas: Iterable[L.Formula] = (),
                 slots: int = 2, extra_open: int = 2):
        formulas = list(formulas)
        self._guard_surveys: dict = {}  # (call, rule) -> the guard's survey solutions
        self.theory = theory
        self.program = theory.program
        everything = [a.formula for a in theory.assumptions] + list(theory.init) + formulas
        # the constants of every formula and of the task join the open enumerations
        self.sorts = Sorts(self.program, extra_open=extra_open, sources=everything + [task if task is not None else theory.task])
        self.table = PerceptTable(self.program, self.sorts, slots=slots, formulas=everything)
        self.evaluator = Evaluator(self.program, self.sorts)
        self.task = task if task is not None else theory.task
        if self.task is None:
            raise UnsupportedError("a theory without a task", None, "give one with `task CALL` or --task")
        self.problems: list[UnsupportedError] = []
        self.instances, self.schemas, self.callers = reachable_instances(self.program, self.task, self.evaluator, self.table,
                                                                         theory.task_span, self.problems)
        if self.problems:
            raise self.problems[0]
        self.by_key = {inst.key: inst for inst in self.instances}
        survey = SurveySource(self.table)
        for a in theory.assumptions:
            self._survey(a.formula, survey)
        for f in list(theory.init) + list(formulas):
            self._survey(f, survey)
        self.table.finalise()
        self._complete_reachability(survey)
        self.weakenings = self._weakenings()
        self.states: dict[int, SymState] = {}
        self.raise_sites: dict[str, dict] = {}  # call -> where its evaluation may stop with an error
        self._stated: Optional[dict[str, str]] = None
        self._fresh = 0
        self._memo: dict[tuple, tuple] = {}  # see _memoised
        self._open_uses = self._open_enumeration_uses(list(theory.assumptions), list(theory.init) + list(formulas))

    @property
    def stated_bounds(self) -> dict[str, str]:
        """Percepts whose fact slots the theory's assumptions make exact: a
        system assumption (:func:`uniqueness_assumption`) says such a percept
        has at most one fact, or one per value of some finite key arguments,
        and there are at least that many slots.  Percept name -> the label."""
        if self._stated is None:
            self._stated = {}
            for a in self.theory.assumptions:
                found = uniqueness_assumption(a, self.program)
                if found is None or found[0] not in self.table.slot_notes:
                    continue
                p, keys = found
                layout = self.table.layouts[p]
                at_most = 1
                for k in keys:  # one fact per value of the key positions
                    info = self.sorts.info(layout.types[k])
                    at_most *= len(info.values) if info.finite and not info.open else layout.slots + 1
                if at_most <= layout.slots:
                    self._stated.setdefault(p, a.tag)
        return self._stated

    @property
    def bound_labels(self) -> tuple[str, ...]:
        """The labels every theorem of this encoding rests on besides those its
        queries used: the assumptions that make its fact slots exact."""
        return tuple(dict.fromkeys(self.stated_bounds.values()))

    def may_raise(self, call: "A.Term | str") -> list:
        """Where the evaluation of ``call``'s rules may stop with a run-time
        error (:class:`~tr_proofs.encode.symbolic.Raise`, in source order);
        empty when it never can.  ``call`` is a term, or a reachable instance's
        key or text as written (an obligation's call)."""
        self.state(0)
        if isinstance(call, str):
            texts = {inst.text: inst.key for inst in self.instances}
            if call not in self.by_key and call not in texts:
                raise InternalError(f"may_raise of {call}, which is no reachable call instance")
            key = texts.get(call, call) if call not in self.by_key else call
        else:
            key = value_key(call)
        return sorted(self.raise_sites.get(key, {}).values(), key=lambda r: (r.span.line, r.span.column) if r.span else (0, 0))

    def history(self, i: int, j: int) -> z3.BoolRef:
        """Part of the Action formula between consecutive states i and j: a rule
        is kept active at j (commit_while, or_while, min_time) only if it was
        the active rule at i."""
        st, before = self.state(j), self.state(i)
        return conj(*[z3.Implies(h, before.active[key]) for key, h in st.held.items()])

    def history_start(self) -> z3.BoolRef:
        """At the start of a run no rule has fired yet: none is kept active."""
        return conj(*[z3.Not(h) for h in self.state(0).held.values()])

    def plain(self, n: int) -> tuple[z3.BoolRef, ...]:
        """Assumptions for states 0..n−1 that keep no rule active beyond its
        guard and let no timed sequence run: the runs the runtime most often
        replays (a run where one is active is confirmed only once given times
        that make it a run of the runtime's clock, search/decode.py); nor may the evaluation stop with
        an error there (the runtime stops, so such a lasso is no run of it)."""
        timed = [(inst.key, sc.index) for inst in self.instances for sc in self.schemas[inst.key]
                 if sc.rule.action is not None and sc.rule.action.timed is not None]
        out = []
        for i in range(n):
            st = self.state(i)
            out.extend(z3.Not(h) for h in st.held.values())
            out.extend(z3.Not(st.active[key]) for key in timed)
            out.extend(neg(r) for r in st.raises.values() if not z3.is_false(r))
        return tuple(out)

    def _weakenings(self) -> list[str]:
        """Constructs encoded by an over-approximation: a proof stays a proof,
        but a counterexample is reported only if the runtime, which keeps the
        history and the clock these constructs need, replays it."""
        notes: list[str] = []
        for inst in self.instances:
            for rule in inst.rules:
                line = f" at line {rule.span.line}" if rule.span is not None else ""
                if rule.while_kind is not None:
                    what = rule.while_kind + (" ... min_time" if rule.min_time is not None else "")
                    note = f"{what}{line}: the rule may be kept active whenever its condition holds (traces keep no history)"
                    if note not in notes:
                        notes.append(note)
                if rule.action is not None and rule.action.timed is not None:
                    note = f"the timed sequence{line}: any of its actions may be the current one (the encoding keeps no clock)"
                    if note not in notes:
                        notes.append(note)
        return notes

    def _open_enumeration_uses(self, assumptions, formulas) -> list[str]:
        """Environment variables and quantified variables of an open enumeration
        type: their Z3 sort has room for ``extra_open`` unnamed values only, so an
        encoding that uses them is bounded."""
        notes: list[str] = []

        def note(type_name: str, what: str) -> None:
            info = self.sorts.info(type_name)
            if info.open:
                text = f"{what} of the open enumeration {type_name} ranges over its named values and {len(info.values) - info.named} unnamed ones"
                if text not in notes:
                    notes.append(text)

        for name, var in self.theory.env.items():
            if isinstance(var.type, A.TypeName) and not var.type.args and var.type.name in self.program.types:
                note(var.type.name, f"the environment variable {name}")
        for f in [a.formula for a in assumptions] + list(formulas):
            for g in L.subformulas(f):
                if isinstance(g, (L.Forall, L.Exists)):
                    for v in g.vars:
                        if isinstance(v.type, A.TypeName) and not v.type.args and v.type.name in self.program.types:
                            note(v.type.name, f"the quantified variable {v.name}")
        return notes

    def _complete_reachability(self, survey: SurveySource) -> None:
        """Recompute which rule can call which instance exactly, over a symbolic
        probe store, and add the instances the survey missed.

        The survey of :func:`~tr_proofs.encode.program.reachable_instances`
        treats every fact as certainly present, so a guard with a negation
        (``not p(X) ~> sub(X)``) has no survey solution there: its call would
        be missing from the instances (an internal error when a state is
        built) or, when another rule makes the same call, from the callers of
        that instance, and then ``do sub(X)`` would be false in a state where
        rule 1 fires and the runtime executes sub(X): an encoding that
        excludes real traces, unsound for proofs.  Here the probe's guard
        solutions are the exact symbolic ones a state has, so the callers
        (the sources of each ``do C`` in :meth:`_build_state`) are complete."""
        while True:
            probe = StatePercepts(self.table, -1)
            callers: dict[str, list[tuple[str, int]]] = {inst.key: [] for inst in self.instances}
            added = False
            for inst in list(self.instances):
                for schema in self.schemas[inst.key]:
                    sols = self._rule_solutions(schema, probe, inst)
                    for o in (o for sol in sols for o in rule_outcomes(self.program, schema.rule, sol.bindings, schema.rule.span, self.evaluator)):
                        if not o.is_call:
                            continue
                        call = o.items[0]
                        if isinstance(call, SymbolicItem):
                            raise UnsupportedError("a procedure call whose arguments come from percepts of infinite type", schema.rule.span)
                        key = value_key(call)
                        if key not in self.by_key:
                            self._add_instance(instantiate_call(self.program, call, schema.rule.span), survey)
                            callers[key] = []
                            added = True
                        else:
                            same_instance(self.program, self.by_key[key], call, schema.rule.span)
                        if (inst.key, schema.index) not in callers[key]:
                            callers[key].append((inst.key, schema.index))
            self.callers = callers
            if not added:
                break
            self.table.finalise()
        # a call graph with a cycle (move_to_table(1) -> unpile(1) -> ...) needs
        # chain depths, so that no call can support itself round the cycle
        try:
            _check_call_graph(self.instances, self.callers)
            self.cyclic = False
        except UnsupportedError:
            self.cyclic = True

    def _add_instance(self, inst: CallInstance, survey: SurveySource) -> None:
        if len(self.instances) >= MAX_INSTANCES:
            raise UnsupportedError(f"more than {MAX_INSTANCES} reachable call instances", self.theory.task_span)
        self.instances.append(inst)
        self.by_key[inst.key] = inst
        schemas = []
        for j, rule in enumerate(inst.rules, start=1):
            schema = RuleSchema(inst, j, rule, keep=action_vars(rule))
            self.evaluator.solve(rule.guard, survey, inst.params(), keep=schema.keep)  # records open positions
            schemas.append(schema)
        self.schemas[inst.key] = schemas

    # ------------------------------------------------------------ approximations
    @property
    def restrictions(self) -> list[str]:
        """Bounds that restrict the state space: a proof resting on them is not a
        proof (reported unknown with the bound named)."""
        stated = {self.table.slot_notes[p] for p in self.stated_bounds if p in self.table.slot_notes}
        notes = [n for n in self.table.approximations if n not in stated] + list(self._open_uses)
        for name in sorted(self.evaluator.bounded):
            notes.append(f"the recursive definition of {name} unfolded to depth {self.evaluator.depth_limit}")
        return notes

    def _survey(self, f: L.Formula, survey) -> None:
        def walk(g: L.Formula, env: Env) -> None:
            if isinstance(g, (L.Forall, L.Exists)):
                env = dict(env)
                for v in g.vars:
                    info = self.sorts.info(v.type)
                    env[v.name] = ZVal(z3.Const(f"survey:{v.name}", info.sort), info.name)
            if isinstance(g, L.Bel):
                self.evaluator.solve(g.query, survey, env)
            for c in L.children(g):
                walk(c, env)

        walk(f, {})

    # ---------------------------------------------------------------- states
    def state(self, i: int) -> SymState:
        st = self.states.get(i)
        if st is None:
            st = self._build_state(i)
            self.states[i] = st
        return st

    def _build_state(self, i: int) -> SymState:
        env, post, typing = {}, {}, []
        for name, var in self.theory.env.items():
            info = self.sorts.info(var.type)
            env[name] = z3.Const(f"{name}@e{i}", info.sort)
            post[name] = z3.Const(f"{name}'@e{i}", info.sort)
            for x in (env[name], post[name]):
                rc = self.sorts.range_constraint(x, var.type)
                if rc is not None:
                    typing.append(rc)
        percepts = StatePercepts(self.table, i)
        typing.extend(percepts.side_constraints)
        st = SymState(i, env, post, percepts, typing=typing)
        for inst in self.instances:
            st.do[inst.key] = z3.Bool(f"do {inst.key}@{i}")
        ac = st.action_constraints
        for inst in self.instances:
            self._call_rules(inst, st, percepts, ac, i)
        # do C: the task, and every call some active rule's chosen outcome makes.
        # Where the call graph has a cycle, each executing call also has its
        # depth in the chain, one more than its caller's: a call cannot then
        # support itself round the cycle, and a belief store on which the chain
        # would come back to a call (the runtime reports the cycle and stops)
        # is the state of no trace.
        depth = {inst.key: z3.Int(f"depth {inst.key}@{i}") for inst in self.instances} if self.cyclic else None
        for inst in self.instances:
            if inst is self.instances[0]:
                ac.append(st.do[inst.key] == TRUE)
                if depth is not None:
                    ac.append(depth[inst.key] == 0)
                continue
            sources = []
            for parent_key, j in self.callers[inst.key]:
                for ch in st.choices[(parent_key, j)]:
                    if ch.outcome.child is not None and ch.outcome.child.key == inst.key:
                        source = conj(st.active[(parent_key, j)], ch.sel if ch.sel is not None else TRUE)
                        if depth is not None:
                            # every caller on the chain puts C one below itself: a
                            # call reached twice (a cycle) has no consistent depth
                            ac.append(z3.Implies(source, depth[inst.key] == depth[parent_key] + 1))
                        sources.append(source)
            ac.append(st.do[inst.key] == disj(sources))
        # the do facts: calls, and the primitive actions of the chosen outcomes
        for inst in self.instances:
            name, _ = A.call_key(inst.call)
            st.templates.append(Template(st.do[inst.key], name, A.head_args(inst.call)))
        for inst in self.instances:
            for schema in self.schemas[inst.key]:
                act = st.active[(inst.key, schema.index)]
                for ch in st.choices[(inst.key, schema.index)]:
                    if ch.outcome.is_call:
                        continue
                    cond = conj(act, ch.sel) if ch.sel is not None else act
                    if ch.outcome.items:
                        # a primitive action is done exactly when its rule is the
                        # active one and this outcome the chosen one: the Action
                        # formula's closed world, labelled (Action) like the rest
                        done = z3.Bool(f"do#{len(st.templates)}@{i}")
                        ac.append(done == cond)
                        cond = done
                    for item in ch.outcome.items:
                        if isinstance(item, SymbolicItem):
                            st.templates.append(Template(cond, item.functor, item.args))
                        else:
                            fn, _ = A.call_key(item)
                            st.templates.append(Template(cond, fn, A.head_args(item)))
        return st

    def _rule_solutions(self, schema: RuleSchema, percepts, inst: CallInstance) -> list:
        """The guard's solutions, and for a commit_while or or_while rule also its
        condition's: when the rule is kept active its action's bindings are the
        condition's ("with the same instantiation of variables")."""
        sols = self.evaluator.solve(schema.rule.guard, percepts, inst.params(), keep=schema.keep)
        if schema.rule.while_cond is not None:
            sols = sols + self._held(schema, percepts, inst)
        return sols

    def _held(self, schema: RuleSchema, percepts, inst: CallInstance) -> list:
        key = (inst.key, schema.index)
        survey = self._guard_surveys.get(key)
        if survey is None:
            with self.evaluator.recording_raises(False):
                survey = self.evaluator.solve(schema.rule.guard, SurveySource(self.table), inst.params(), keep=schema.keep)
            self._guard_surveys[key] = survey
        return held_solutions(self.evaluator, schema.rule, survey, percepts, schema.keep)

    def _call_rules(self, inst: CallInstance, st: SymState, percepts, ac: list, i: int) -> None:
        """The active rule of ``inst`` in state i (the Action formula).

        A plain rule is active when C executes, its guard holds and no earlier
        guard does.  The runtime also keeps a rule active across re-evaluations
        (the manual's commit_while, or_while and min_time); traces keep no
        history, so the encoding lets such a rule be *held* in any state where
        its condition holds (any state at all with min_time): a held
        commit_while rule is the active rule whatever the earlier guards say, a
        held or_while rule continues unless an earlier guard holds.  Every run of
        the runtime is a trace of this encoding (an over-approximation)."""
        do_c = st.do[inst.key]
        schemas = self.schemas[inst.key]
        held: dict[int, z3.BoolRef] = {}
        for schema in schemas:
            rule = schema.rule
            if rule.while_kind is None:
                continue
            h = z3.Bool(f"held({inst.key}, {schema.index})@{i}")
            held[schema.index] = h
            st.held[(inst.key, schema.index)] = h
            if rule.min_time is not None or rule.while_cond is None:
                condition = TRUE
            else:
                condition = disj(x.constraint for x in self._held(schema, percepts, inst))
            ac.append(z3.Implies(h, conj(do_c, condition)))
        if len(held) > 1:
            ac.append(z3.AtMost(*held.values(), 1))
        commits = [h for j, h in held.items() if self.schemas[inst.key][j - 1].rule.while_kind == "commit_while"]
        committed = disj(commits)
        earlier = FALSE
        raises: list[z3.BoolRef] = []
        for schema in schemas:
            j = schema.index
            with self.evaluator.recording_raises() as recorded:
                sols = self._rule_solutions(schema, percepts, inst) if j in held else \
                    self.evaluator.solve(schema.rule.guard, percepts, inst.params(), keep=schema.keep)
                guard_sols = self.evaluator.solve(schema.rule.guard, percepts, inst.params(), keep=schema.keep) if j in held else sols
            if recorded:
                # the runtime evaluates rule j only when no earlier rule fired
                # (held or not: an over-approximation either way)
                sites = self.raise_sites.setdefault(inst.key, {})
                for r in recorded:
                    sites.setdefault((r.what, r.span.line if r.span else 0), r)
                raises.append(conj(neg(earlier), disj(_unique(r.constraint for r in recorded))))
            g = disj(x.constraint for x in guard_sols)
            st.guard[(inst.key, j)] = g
            base = g
            kept = FALSE
            if j in held:
                if schema.rule.while_kind == "commit_while":
                    kept = held[j]
                else:  # or_while (and the older `while`): continued unless an earlier rule fires
                    base = disj([g, held[j]])
            act = z3.Bool(f"active({inst.key}, {j})@{i}")
            st.active[(inst.key, j)] = act
            ac.append(act == conj(do_c, disj([kept, conj(neg(committed), base, neg(earlier))])))
            earlier = disj([earlier, base])
            st.choices[(inst.key, j)] = self._choices(inst, schema, sols, act, ac, i)
        if raises:
            st.raises[inst.key] = conj(do_c, disj(raises))

    def _choices(self, inst: CallInstance, schema: RuleSchema, sols, act, ac, i) -> list[RuleChoice]:
        groups: dict = {}
        order: list = []
        for s, o in ((s, o) for s in sols for o in rule_outcomes(self.program, schema.rule, s.bindings, schema.rule.span, self.evaluator)):
            if o.is_call:
                o.child = self.by_key.get(value_key(o.items[0]))
                if o.child is None:
                    raise InternalError(f"call {print_term(o.items[0])} missing from the reachable instances")
                same_instance(self.program, o.child, o.items[0], schema.rule.span)
            key = outcome_key(o)
            if key is None:
                key = ("#sym", len(order))
            if key in groups:
                groups[key][1].append(s)
            else:
                groups[key] = (o, [s])
                order.append(key)
        choices = []
        if len(order) == 1:
            o, ss = groups[order[0]]
            choices.append(RuleChoice(o, disj(x.constraint for x in ss), None, ss))
            return choices
        sels = []
        for n, key in enumerate(order):
            o, ss = groups[key]
            cond = disj(x.constraint for x in ss)
            sel = z3.Bool(f"choice({inst.key}, {schema.index}, {n})@{i}")
            sels.append(sel)
            ac.append(z3.Implies(sel, conj(act, cond)))
            choices.append(RuleChoice(o, cond, sel, ss))
        if sels:
            ac.append(z3.Implies(act, z3.Or(*sels)))
            if len(sels) > 1:
                ac.append(z3.AtMost(*sels, 1))
        return choices

    # ------------------------------------------------------------- formulas
    def fresh(self, prefix: str) -> str:
        self._fresh += 1
        return f"{prefix}!{self._fresh}"

    def state_formula(self, f: L.Formula, i: int, env: Env, *, post_env: bool = False) -> z3.BoolRef:
        """A temporal-free formula at state i.  ``post_env``: unprimed environment
        variables are read in ε′_i (the consequent of an action assertion)."""
        if not env:
            return self._memoised(("state", i, post_env), (f,), lambda: self._sf(f, self.state(i), {}, post_env))
        st = self.state(i)
        return self._sf(f, st, env, post_env)

    def _memoised(self, key: tuple, parts: tuple, build: Callable[[], z3.BoolRef]) -> z3.BoolRef:
        """The constraint ``build()`` made for ``key`` and the objects ``parts``
        (an assumption, a formula: by identity, held so that no id is reused),
        made once per encoding: every search and kernel query of an obligations
        run asks for the same sensor and action assertions, windows and
        ``init`` at the same states.  The encoding of a formula at real states
        (never a loop-target view) with no rigid variables bound depends on
        nothing else, so the constraint is the one ``build()`` would make again
        (up to the names of fresh bound variables).  Not while the evaluator
        records run-time errors: a recording caller must see every raise site
        that building records."""
        if self.evaluator._raises is not None:
            return build()
        full = key + tuple(id(x) for x in parts)
        hit = self._memo.get(full)
        if hit is not None and all(a is b for a, b in zip(hit[0], parts)):
            return hit[1]
        c = build()
        self._memo[full] = (parts, c)
        return c

    def _sf(self, f: L.Formula, st: SymState, env: Env, post_env: bool) -> z3.BoolRef:
        sf = lambda g, e=env: self._sf(g, st, e, post_env)  # noqa: E731
        if isinstance(f, L.BoolConst):
            return z3.BoolVal(f.value)
        if isinstance(f, L.Not):
            return neg(sf(f.arg))
        if isinstance(f, L.And):
            return conj(sf(f.left), sf(f.right))
        if isinstance(f, L.Or):
            return disj([sf(f.left), sf(f.right)])
        if isinstance(f, (L.Implies, L.Entails)):
            return z3.Implies(sf(f.left), sf(f.right))
        if isinstance(f, L.Iff):
            return sf(f.left) == sf(f.right)
        if isinstance(f, L.Prop):
            table = st.post if (f.primed or post_env) else st.env
            return table[f.name]
        if isinstance(f, L.Compare):
            return self._compare(f, lambda ref: (st.post if (ref.primed or post_env) else st.env)[ref.name], env)
        if isinstance(f, L.Bel):
            if f.guard:
                return self.evaluator.holds(f.query, st.percepts, env)
            # the runtime would stop where the query raises, which no truth
            # value of the formula means (the reference semantics raises too)
            with self.evaluator.recording_raises() as recorded:
                holds = self.evaluator.holds(f.query, st.percepts, env)
            stops = [r for r in recorded if _may_hold(r.constraint)]
            if stops:
                raise UnsupportedError(f"a bel query that may stop with a run-time error ({stops[0].what})",
                                       f.span or stops[0].span,
                                       "the runtime stops there; write the query so that it cannot "
                                       "(bind the variable first, or rule the error out in the query)")
            return holds
        if isinstance(f, L.Do):
            return self._do(f.action, st, env)
        if isinstance(f, L.Active):
            # a call that is no reachable instance never executes, so it has no
            # active rule: exact, since the instances include every call some
            # belief store can reach (_complete_reachability); the resolver
            # checks that the rule number exists
            act = st.active.get((self._call_key(f.call, env, f), f.rule))
            return act if act is not None else FALSE
        if isinstance(f, L.Raises):
            # no recorded raise site (or no reachable instance): the evaluation
            # of the call's rules never stops with an error
            return st.raises.get(self._call_key(f.call, env, f), FALSE)
        if isinstance(f, (L.Forall, L.Exists)):
            return self._quantifier(f, env, sf, st)
        if isinstance(f, (L.Next, L.Always, L.Eventually, L.Until, L.Unless)):
            raise InternalError("a temporal operator reached the state-formula encoder")
        raise InternalError(f"cannot encode {type(f).__name__}")

    def _call_key(self, call: A.Term, env: Env, f: L.Formula) -> str:
        """The instance key (by value) of the call in ``active(C, j)`` or
        ``raises(C)``, with the quantified variables of ``env`` that have
        concrete values put in; a call still holding a variable (one ranging
        over an infinite type) is not encoded."""
        names = set(A.term_vars(call))
        if names:
            values = {n: env[n] for n in names if isinstance(env.get(n), A.Term)}
            call = A.substitute_term(call, values)
            if set(A.term_vars(call)):
                raise UnsupportedError(f"the call {print_term(call)} with a variable over an infinite type in {type(f).__name__.lower()}(...)",
                                       f.span, "quantify the variable over a finite type, or name the call")
        return value_key(call)

    def env_formula(self, f: L.Formula, position: int, env: Env) -> z3.BoolRef:
        """A temporal-free environment formula at env position p (ε_{p/2} for even
        p, ε′_{(p-1)/2} for odd p): the leaves of physics assumptions."""
        st = self.state(position // 2)
        table = st.env if position % 2 == 0 else st.post

        def leaf(g: L.Formula, e: Env) -> z3.BoolRef:
            if isinstance(g, L.BoolConst):
                return z3.BoolVal(g.value)
            if isinstance(g, L.Not):
                return neg(leaf(g.arg, e))
            if isinstance(g, L.And):
                return conj(leaf(g.left, e), leaf(g.right, e))
            if isinstance(g, L.Or):
                return disj([leaf(g.left, e), leaf(g.right, e)])
            if isinstance(g, L.Implies):
                return z3.Implies(leaf(g.left, e), leaf(g.right, e))
            if isinstance(g, L.Iff):
                return leaf(g.left, e) == leaf(g.right, e)
            if isinstance(g, L.Prop):
                return table[g.name]
            if isinstance(g, L.Compare):
                return self._compare(g, lambda ref: table[ref.name], e)
            if isinstance(g, (L.Forall, L.Exists)):
                return self._quantifier(g, e, lambda b, e2: leaf(b, e2), None)
            raise InternalError(f"{type(g).__name__} in an environment formula")

        return leaf(f, env)

    def _quantifier(self, f, env: Env, body_fn, st: Optional[SymState]) -> z3.BoolRef:
        one = self._do_one_point(f, env, body_fn, st) if st is not None else None
        if one is not None:
            return one
        is_forall = isinstance(f, L.Forall)
        combine = (lambda cs: conj(*cs)) if is_forall else disj
        # finite domains are expanded; infinite ones become Z3 quantifiers
        envs: list[Env] = [dict(env)]
        bound: list[z3.ExprRef] = []
        ranges: list[z3.BoolRef] = []
        for v in f.vars:
            dom = self.sorts.domain(v.type)
            info = self.sorts.info(v.type)
            if dom is not None:
                envs = [dict(e, **{v.name: val}) for e in envs for val in dom]
            else:
                x = z3.Const(self.fresh(v.name), info.sort)
                bound.append(x)
                rc = self.sorts.range_constraint(x, v.type)  # nat: 0 =< x
                if rc is not None:
                    ranges.append(rc)
                envs = [dict(e, **{v.name: ZVal(x, info.name)}) for e in envs]
        body = combine([body_fn(f.body, e) for e in envs])
        if not bound:
            return body
        if ranges:
            body = z3.Implies(conj(*ranges), body) if is_forall else conj(conj(*ranges), body)
        return z3.ForAll(bound, body) if is_forall else z3.Exists(bound, body)

    def _member(self, value: SVal, q: L.QVar, span) -> z3.BoolRef:
        """The value is one of the quantified variable's type, compared by value
        as the reference semantics does (3.0 is the int 3): the condition under
        which the one-point rule ∀x:T. (x = t ⇒ B) ⟶ (t ∈ T ⇒ B[x := t]) may
        instantiate x := t (no x of type T equals a t outside T, and then the
        quantifier holds vacuously)."""
        info = self.sorts.info(q.type)
        if isinstance(value, ZVal):
            x = value.expr
            if info.kind in ("num", "int", "range") and z3.is_arith(x):
                parts = [] if info.kind == "num" or x.sort() == z3.IntSort() else [z3.IsInt(x)]
                if info.name == "nat":
                    parts.append(x >= 0)
                if info.kind == "range":
                    parts.append(disj([x == v.value.numerator for v in info.values]))
                return conj(*parts)
            if info.kind in ("enum", "bool") and x.sort() == info.sort:
                return TRUE
        elif isinstance(value, A.Num) and info.kind in ("num", "int", "range"):
            n = value.value
            if info.kind == "num":
                return TRUE
            if info.kind == "int":
                return z3.BoolVal(n.denominator == 1 and (info.name != "nat" or n >= 0))
            return z3.BoolVal(any(n == v.value for v in info.values))
        elif isinstance(value, (A.Atom, A.Compound)) and info.kind in ("enum", "bool") and not A.head_args(value):
            name = A.head_name(value)
            if any(v.name == name for v in info.values[:info.named]):
                return TRUE
            if info.open:
                # an atom that no closed enumeration names may be an unnamed
                # value of an open one (the reference semantics' candidates)
                return z3.BoolVal(not any(name == v.name for td in self.program.types.values()
                                          if isinstance(td.body, A.EnumType) and not td.body.open
                                          for v in td.body.values if isinstance(v, A.Atom)))
            return FALSE  # a closed enumeration (or bool) has exactly its named values
        raise UnsupportedError(f"the one-point rule for {q.name}: {q.name} has type {info.name}, "
                               f"but the value it is matched with is not of that kind", span or q.span)

    def _do_one_point(self, f, env: Env, body_fn, st: SymState) -> Optional[z3.BoolRef]:
        """∃x̄. do p(..x̄..) ∧ B  ⟶  ⋁ over the possible do facts p(..v̄..): present ∧ B(v̄),
        and ∀x̄. do p(..x̄..) ⇒ B  ⟶  ⋀ (present ⇒ B(v̄)).  Exact, and it keeps Z3
        quantifiers out of the state constraints."""
        is_forall = isinstance(f, L.Forall)
        body = f.body
        if is_forall:
            if not isinstance(body, (L.Implies, L.Entails)):
                return None
            do, rest = body.left, body.right
        else:
            parts = _conjuncts(body)
            if not parts or not isinstance(parts[0], L.Do):
                return None
            do = parts[0]
            rest = L.conj(parts[1:])
        if not isinstance(do, L.Do) or not isinstance(do.action, A.Compound):
            return None
        pattern = do.action
        qvars = {v.name: v for v in f.vars}
        names = set(qvars)
        positions: dict[str, int] = {}
        for k, a in enumerate(pattern.args):
            if isinstance(a, A.Var) and a.name in names and a.name not in positions:
                positions[a.name] = k
        if set(positions) != names:
            return None
        out = []
        for t in st.templates:
            if t.functor != pattern.functor or len(t.args) != len(pattern.args):
                continue
            e = dict(env)
            for name, k in positions.items():
                e[name] = t.args[k]
            # x̄ := the fact's arguments only where they are values of x̄'s types
            member = [self._member(t.args[k], qvars[name], do.span) for name, k in positions.items()]
            present = conj(t.cond, *member, *[self._match(p, v, e) for p, v in zip(pattern.args, t.args)])
            if z3.is_false(present):
                continue
            b = body_fn(rest, e)
            out.append(z3.Implies(present, b) if is_forall else conj(present, b))
        return conj(*out) if is_forall else disj(out)

    def _compare(self, f: L.Compare, ref_fn: Callable, env: Env) -> z3.BoolRef:
        """A comparison in a formula holds only where every divisor in it is
        non-zero (docs/language.md): ``x / 0 = x / 0`` is false, as in
        logic/semantics.py, never Z3's total division."""
        divisors: list[z3.ArithRef] = []
        cmp = self._compare_defined(f, ref_fn, env, divisors)
        return conj(*[d != 0 for d in divisors], cmp)

    def _compare_defined(self, f: L.Compare, ref_fn: Callable, env: Env, divisors: list) -> z3.BoolRef:
        lt, rt = self._term_type(f.left, env), self._term_type(f.right, env)
        t = lt or rt
        lv = self._term(f.left, ref_fn, env, t, divisors)
        rv = self._term(f.right, ref_fn, env, t, divisors)
        if isinstance(lv, A.Term) and isinstance(rv, A.Term):
            eq = terms_equal(lv, rv)
            if f.op == "=":
                return z3.BoolVal(eq)
            if f.op == "\\=":
                return z3.BoolVal(not eq)
        lz = lv if not isinstance(lv, A.Term) else self._const(lv, t, f)
        rz = rv if not isinstance(rv, A.Term) else self._const(rv, t, f)
        if lz.sort() != rz.sort():
            if z3.is_arith(lz) and z3.is_arith(rz):
                lz = z3.ToReal(lz) if lz.sort() == z3.IntSort() else lz
                rz = z3.ToReal(rz) if rz.sort() == z3.IntSort() else rz
            else:
                # values of two different sorts: the resolver rejects comparing
                # two types, and atoms of two enumerations may share a name, so
                # no constant answer is the runtime's
                raise UnsupportedError(f"the comparison {f.op} of values of types {lt or t} and {rt or t}", f.span)
        op = f.op
        if op == "=":
            return lz == rz
        if op == "\\=":
            return lz != rz
        return {"<": lz < rz, ">": lz > rz, "=<": lz <= rz, ">=": lz >= rz}[op]

    def _const(self, v: A.Term, t: Optional[str], f) -> z3.ExprRef:
        if isinstance(v, A.Num):
            if t in ("int", "nat") or (t is not None and self.sorts.info(t).kind == "range"):
                if v.value.denominator == 1:
                    return z3.IntVal(v.value.numerator)
            return num_val(v.value)
        if t is None:
            raise UnsupportedError(f"a comparison of {print_term(v)} whose type is unknown", f.span)
        return self.sorts.const(v, t)

    def _term_type(self, t: A.Term, env: Env) -> Optional[str]:
        if isinstance(t, L.EnvRef):
            var = self.theory.env[t.name]
            return self.sorts.info(var.type).name
        if isinstance(t, A.Var):
            v = env.get(t.name)
            if isinstance(v, ZVal):
                return v.type
            return None
        if isinstance(t, A.Num):
            return None
        if isinstance(t, (A.BinOp, A.UnOp)):
            return "num"
        return None

    def _term(self, t: A.Term, ref_fn: Callable, env: Env, t_type: Optional[str], divisors: Optional[list] = None):
        """The term's value; the divisor of every ``/`` is added to ``divisors``
        (the caller makes the formula false where one is 0)."""
        if isinstance(t, L.EnvRef):
            return ref_fn(t)
        if isinstance(t, A.Var):
            if t.name not in env:
                raise InternalError(f"unbound formula variable {t.name}")
            v = env[t.name]
            return v.expr if isinstance(v, ZVal) else v
        if isinstance(t, (A.Num, A.Atom)):
            return t
        if isinstance(t, A.BinOp):
            l = self._arith(self._term(t.left, ref_fn, env, "num", divisors))
            r = self._arith(self._term(t.right, ref_fn, env, "num", divisors))
            if t.op == "/" and divisors is not None:
                divisors.append(r)
            return {"+": l + r, "-": l - r, "*": l * r, "/": l / r}[t.op]
        if isinstance(t, A.UnOp) and t.op == "-":
            return -self._arith(self._term(t.arg, ref_fn, env, "num", divisors))
        raise UnsupportedError(f"the term {print_term(t)} in a formula", t.span)

    def _arith(self, v) -> z3.ArithRef:
        if isinstance(v, A.Num):
            return num_val(v.value)
        if isinstance(v, A.Term):
            raise UnsupportedError(f"arithmetic on {print_term(v)}", v.span)
        if v.sort() == z3.IntSort():
            return z3.ToReal(v)
        return v

    def _do(self, pattern: A.Term, st: SymState, env: Env) -> z3.BoolRef:
        if isinstance(pattern, A.TupleTerm) and not pattern.items:
            # do (): no primitive action is executing
            prims = [t.cond for t in st.templates if t.functor in self.program.actions]
            return neg(disj(prims))
        name, arity = A.call_key(pattern)
        args = A.head_args(pattern)
        out = []
        for t in st.templates:
            if t.functor != name or len(t.args) != arity:
                continue
            cs = [t.cond]
            for p, v in zip(args, t.args):
                cs.append(self._match(p, v, env))
            out.append(conj(*cs))
        return disj(out)

    def _match(self, p: A.Term, v: SVal, env: Env) -> z3.BoolRef:
        if isinstance(p, A.Var):
            if p.anonymous:
                return TRUE
            if p.name not in env:
                raise InternalError(f"unbound variable {p.name} in do")
            return self.evaluator._equal(env[p.name], v)
        if isinstance(v, ZVal):
            return self.evaluator._equal(p, v)
        if isinstance(p, A.Compound) and p.args:
            if not isinstance(v, A.Compound) or p.functor != v.functor or len(p.args) != len(v.args):
                return FALSE  # another functor, arity or kind of term: never equal by value
            return conj(*[self._match(a, b, env) for a, b in zip(p.args, v.args)])
        names = set(A.term_vars(p))
        if names:
            # a list or tuple pattern: its variables' concrete values put in
            p = A.substitute_term(p, {n: env[n] for n in names if isinstance(env.get(n), A.Term)})
            if any(True for _ in A.term_vars(p)) or isinstance(v, ZVal) or not A.is_ground(v):
                raise UnsupportedError(f"the pattern {print_term(p)} in do (a variable over an infinite type inside a list or tuple)", p.span)
        return z3.BoolVal(terms_equal(p, v))  # two ground terms: equal by value, as the runtime compares

    # ---------------------------------------------------------- assumptions
    def assertion_constraint(self, a: Assumption, i: int) -> z3.BoolRef:
        """A sensor or action assertion at state i."""
        return self._memoised(("assertion", i), (a, a.formula), lambda: self._assertion(a.formula, i, {}, a.kind))

    def _assertion(self, f: L.Formula, i: int, env: Env, kind: str) -> z3.BoolRef:
        if isinstance(f, L.Forall):
            # ∀x̄. do p(..x̄..) |- E(x̄): one conjunct per do fact that may be present
            one = self._do_one_point(f, env, lambda g, e: self.state_formula(g, i, e, post_env=(kind == "action")), self.state(i))
            if one is not None:
                return one
            return self._quantifier(f, env, lambda body, e: self._assertion(body, i, e, kind), self.state(i))
        if not isinstance(f, L.Entails):
            raise InternalError("an assertion without |-")
        left = self.state_formula(f.left, i, env)
        right = self.state_formula(f.right, i, env, post_env=(kind == "action"))
        return z3.Implies(left, right)

    def frame_constraint(self, i: int) -> z3.BoolRef:
        st = self.state(i)
        return conj(*[st.env[v] == st.post[v] for v in self.theory.env if v not in self.theory.actuated])

    def window(self, vars_: tuple[L.QVar, ...], f: L.Formula, i: int, j: int, env: Env) -> z3.BoolRef:
        """A window formula with state i now and state j next."""
        if not env:
            return self._memoised(("window", i, j), (f,) + tuple(vars_),
                                  lambda: self.window_on(vars_, f, self.state(i), self.state(j), {}))
        return self.window_on(vars_, f, self.state(i), self.state(j), env)

    def window_on(self, vars_: tuple[L.QVar, ...], f: L.Formula, now: SymState, nxt: SymState, env: Env) -> z3.BoolRef:
        """A window formula with ``now`` and ``nxt`` the two states (``nxt`` may
        be a :class:`LoopTarget` view: the state a lasso loops back to)."""
        one = self._window_one_point(vars_, f, now, nxt, env)
        if one is not None:
            return one
        if vars_:
            q = L.Forall(vars_, f)
            return self._quantifier(q, env, lambda body, e: self._window(body, now, nxt, e), None)
        return self._window(f, now, nxt, env)

    def _window(self, f: L.Formula, now: SymState, nxt: SymState, env: Env) -> z3.BoolRef:
        if isinstance(f, L.Next):
            return self._sf(f.arg, nxt, env, False)
        if not L.is_temporal(f):
            return self._sf(f, now, env, False)
        w = lambda g: self._window(g, now, nxt, env)  # noqa: E731
        if isinstance(f, L.Not):
            return neg(w(f.arg))
        if isinstance(f, L.And):
            return conj(w(f.left), w(f.right))
        if isinstance(f, L.Or):
            return disj([w(f.left), w(f.right)])
        if isinstance(f, L.Implies):
            return z3.Implies(w(f.left), w(f.right))
        if isinstance(f, L.Iff):
            return w(f.left) == w(f.right)
        if isinstance(f, (L.Forall, L.Exists)):
            # a rigid variable inside the window: quantified over the two states at once
            if isinstance(f, L.Forall):
                one = self._window_one_point(f.vars, f.body, now, nxt, env)
                if one is not None:
                    return one
            return self._quantifier(f, env, lambda body, e: self._window(body, now, nxt, e), None)
        raise InternalError(f"{type(f).__name__} in a window formula")

    def _window_one_point(self, vars_, f, now: SymState, nxt: SymState, env) -> Optional[z3.BoolRef]:
        """∀x̄. (… ∧ t = x ∧ …) ⇒ B  ⟶  the same with x := t (t read in ``now``)."""
        if not vars_ or not isinstance(f, L.Implies) or L.is_temporal(f.left):
            return None
        names = {v.name: v for v in vars_}
        found: dict[str, L.Compare] = {}
        for c in _conjuncts(f.left):
            if isinstance(c, L.Compare) and c.op == "=":
                for side, other in ((c.left, c.right), (c.right, c.left)):
                    if isinstance(side, A.Var) and side.name in names and side.name not in found and not _mentions(other, names):
                        found[side.name] = (other, c)
        if set(found) != set(names):
            return None
        e = dict(env)
        member = []
        for name, (term, c) in found.items():
            declared = self.sorts.info(names[name].type)
            t_type = self._term_type(term, env) or declared.name
            # a divisor of t that is 0 makes the conjunct `t = x` false, and it
            # is still encoded in the implication below: the instance is exact
            val = self._term(term, lambda ref: (now.post if ref.primed else now.env)[ref.name], env, t_type)
            if isinstance(val, A.Term):
                e[name] = val
            else:
                # the value keeps its own type (a num read where x is an int)
                own = declared.name if val.sort() == declared.sort else t_type
                e[name] = ZVal(val, own)
            member.append(self._member(e[name], names[name], c.span))
        # ∀x:T. (t = x ∧ C) ⇒ B  ⟶  t ∈ T ⇒ (C ⇒ B)[x := t]
        return z3.Implies(conj(*member), self._window(f, now, nxt, e))


class LoopTarget:
    """The state that the last state of a lasso loops back to, as one symbolic
    state, for incremental bounded model checking.

    With selectors l_0 … l_{n−1} (exactly one true at bound n: "state n−1 is
    followed by state j"), every symbol x of the view is the chain

        x̂_0 = x@0,    x̂_p = if l_p then x@p else x̂_{p−1}

    so at bound n, x̂_{n−1} is x at the loop target.  The chain is extended by
    one term per symbol and state, so a window assumption from the last state
    back to the loop target costs one constraint per bound instead of one per
    possible target: the encoding stays linear in the bound.  The view is a
    term-level definition (no assertion), so it restricts nothing."""

    def __init__(self, enc: "TheoryEncoding"):
        self.enc = enc
        self.length = 0
        self.view: Optional[SymState] = None
        self.chain: list = []  # (a state's percepts, its selector): the arrival ranks' chain, made on use

    def _rank(self, name: str, pos: int, n: int) -> z3.ArithRef:
        expr = self.chain[0][0].rank(name, pos)
        for percepts, selector in self.chain[1:n]:
            expr = z3.If(selector, percepts.rank(name, pos), expr)
        return expr

    def extend(self, st: SymState, selector: z3.BoolRef) -> SymState:
        """Add state ``st`` (the next one, in order) under its selector."""
        if st.index != self.length:
            raise InternalError(f"loop target extended with state {st.index}, expected {self.length}")
        self.length += 1
        self.chain.append((st.percepts, selector))
        rank_of = lambda name, pos, n=self.length: self._rank(name, pos, n)  # noqa: E731
        old = self.view
        if old is None:
            self.view = SymState(-1, dict(st.env), dict(st.post),
                                 st.percepts.view(dict(st.percepts.present), dict(st.percepts.slots), rank_of),
                                 do=dict(st.do), active=dict(st.active),
                                 templates=[Template(t.cond, t.functor, t.args) for t in st.templates])
            return self.view
        pick = lambda new, prev: z3.If(selector, new, prev)  # noqa: E731
        slots = {}
        for name, rows in old.percepts.slots.items():
            new_rows = st.percepts.slots[name]
            slots[name] = [(pick(f2, f1), tuple(ZVal(pick(v2.expr, v1.expr), v1.type) for v1, v2 in zip(vals1, vals2)))
                           for (f1, vals1), (f2, vals2) in zip(rows, new_rows)]
        if len(st.templates) != len(old.templates):
            raise InternalError("states with different do templates")
        templates = []
        for t_old, t_new in zip(old.templates, st.templates):
            if t_old.functor != t_new.functor or len(t_old.args) != len(t_new.args):
                raise InternalError("states with different do templates")
            args = []
            for a_old, a_new in zip(t_old.args, t_new.args):
                if isinstance(a_old, ZVal) and isinstance(a_new, ZVal):
                    args.append(ZVal(pick(a_new.expr, a_old.expr), a_old.type))
                elif not isinstance(a_old, ZVal) and not isinstance(a_new, ZVal) and terms_equal(a_old, a_new):
                    args.append(a_old)
                else:
                    raise InternalError("states with different do templates")
            templates.append(Template(pick(t_new.cond, t_old.cond), t_old.functor, tuple(args)))
        self.view = SymState(
            -1,
            {n: pick(st.env[n], v) for n, v in old.env.items()},
            {n: pick(st.post[n], v) for n, v in old.post.items()},
            st.percepts.view({key: pick(st.percepts.present[key], v) for key, v in old.percepts.present.items()}, slots, rank_of),
            do={key: pick(st.do[key], v) for key, v in old.do.items()},
            active={key: pick(st.active[key], v) for key, v in old.active.items()},
            templates=templates,
        )
        return self.view


def _check_call_graph(instances: list[CallInstance], callers: dict[str, list[tuple[str, int]]]) -> None:
    edges: dict[str, set[str]] = {inst.key: set() for inst in instances}
    for child, sources in callers.items():
        for parent, _ in sources:
            edges.setdefault(parent, set()).add(child)
    check_acyclic(edges)


def uniqueness_assumption(a: Assumption, program) -> Optional[tuple[str, tuple[int, ...]]]:
    """``(p, keys)`` when ``a`` is a system assumption saying that in any belief
    store the facts of p agree wherever they agree on the argument positions
    ``keys`` (none: at most one fact of p)::

        ∀x̄ ȳ. G(bel p(t̄) ∧ bel p(ū) ⇒ x1 = y1 ∧ … ∧ xm = ym)

    where at each position ti and ui are the same variable k (a key) or two
    distinct variables xj, yj equated on the right; the ∀ may stand inside or
    outside the G, and every variable has exactly p's argument type there, so
    the quantifiers range over every fact.  Else None."""
    if a.kind != "system":
        return None
    f, qvars, always = a.formula, {}, 0
    while isinstance(f, (L.Forall, L.Always)):
        if isinstance(f, L.Always):
            always += 1
        else:
            for v in f.vars:
                qvars[v.name] = v.type
        f = f.body if isinstance(f, L.Forall) else f.arg
    if always != 1 or not isinstance(f, L.Implies) or not isinstance(f.left, L.And):
        return None
    sides = [f.left.left, f.left.right]
    if not all(isinstance(s, L.Bel) and isinstance(s.query, A.Query) and isinstance(s.query.term, A.Compound) for s in sides):
        return None
    t1, t2 = (s.query.term for s in sides)
    info = program.percepts.get(t1.functor)
    if info is None or t2.functor != t1.functor or len(t1.args) != len(t2.args) or len(t1.args) != len(info.sig.params):
        return None
    if not all(isinstance(x, A.Var) and not x.anonymous and x.name in qvars for x in t1.args + t2.args):
        return None
    keys, needed, used = [], set(), []
    for i, (x, y, p) in enumerate(zip(t1.args, t2.args, info.sig.params)):
        want = _param_type_name(p)
        if any(qvars[v.name] is None or print_type(qvars[v.name]) != want for v in (x, y)):
            return None
        if x.name == y.name:
            keys.append(i)
            used.append(x.name)
        else:
            needed.add(frozenset((x.name, y.name)))
            used += [x.name, y.name]
    if len(set(used)) != len(used):
        return None  # a variable in two positions
    got = set()
    for c in _conjuncts(f.right):
        if not (isinstance(c, L.Compare) and c.op == "=" and isinstance(c.left, A.Var) and isinstance(c.right, A.Var)):
            return None
        got.add(frozenset((c.left.name, c.right.name)))
    if not needed or not needed <= got:
        return None
    return t1.functor, tuple(keys)


def _unique(cs: Iterable[z3.BoolRef]) -> list[z3.BoolRef]:
    seen: dict[int, z3.BoolRef] = {}
    for c in cs:
        seen.setdefault(c.get_id(), c)
    return list(seen.values())


def _conjuncts(f: L.Formula) -> list[L.Formula]:
    if isinstance(f, L.And):
        return _conjuncts(f.left) + _conjuncts(f.right)
    return [f]


def _mentions(t: A.Term, names) -> bool:
    return any(v in names for v in A.term_vars(t))


def _may_hold(c: z3.BoolRef) -> bool:
    """Whether a raise site's path condition may hold: false only when Z3
    shows it cannot (``X > 0`` before ``1 / X``); unknown counts as may."""
    return not z3.is_false(c) and not shown_unsat(c, timeout=2.0)
