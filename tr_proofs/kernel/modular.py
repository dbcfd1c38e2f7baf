"""Modular regression: one rule of a procedure, for every value of its parameters.

An obligation of ``tr-prove obligations`` is about one call instance
(``makeTower([2, 5, 9, 6])``).  The rule here is about a procedure P whose
parameters are symbolic (:mod:`tr_proofs.encode.parametric`: a ``list(T)``
parameter stands for every list of at most N items of the finite type T), and
about a rule j > 1 of P whose action calls a procedure.  It proves the rule's
regression from one named premise, the *contract* of the called procedure:

    D(v̄)    the call rule j makes (``move_to_block(Block1, Block2)`` with
            Block1, Block2 taken from the list by the guard's pattern)
    g1(D)   the guard of the first rule of D's procedure, for D's arguments
            (its goal: ``on(Block1, Block2)``)
    H(D)    G((do D W bel g1(D)) ⇒ F bel g1(D)): kept called, D achieves its goal

The rule::

      for every v̄ (list lengths ≤ N, items in their types) and all belief
      stores S, S′ in which rule j is C = P(v̄)'s active rule:
        (L1) every solution of guard j in S and every one in S′ give the same
             action D(v̄)
        (L2) g1(D(v̄)) has no solution in S
        (L3) no evaluation of guards 1..j or of g1(D) in S, S′ may stop with
             a run-time error
                                    (one Z3 query, unsat, over all lengths)
      (M)  if D calls P itself, its list argument is shorter than v̄'s list
    ─────────────────────────────────────────────────────────────────────────
      for every such v̄ and every consistent trace of any theory over the
      program:   H(D(v̄)) ⇒ G(active(P(v̄), j) ⇒ F ¬active(P(v̄), j))

Soundness.  Take v̄, a trace τ on which H(D(v̄)) holds, and a state i with
active(C, j), and suppose active(C, j) held at every m ≥ i.  At each such m
rule j is C's active rule in β_m's belief store, so (rules with ``while`` or
``min_time`` being refused, the active rule is the first rule whose guard has a
solution there) the runtime's action for it is the action of guard j's first
solution, which by (L1) is D(v̄) at every m (L1 compares any two stores, so
the action cannot change from one state to another); by the Action formula
(it holds by construction of β) D(v̄) is executing: ``do D(v̄)`` at every
m ≥ i.  So (do D W bel g1(D)) holds at i, and H gives some k ≥ i with
``bel g1(D)`` at k, where rule j is still active: (L2) says g1(D) has no
solution in β_k's store, a contradiction.  Hence F ¬active(C, j) from i.
The runtime puts D among β_m's ``do`` facts because D is the next call of
the chain (``Evaluation.do_facts`` holds every call of the chain; when the run
stops with an error inside D's rules the chain still ends at D).  A state
whose evaluation raises without a chain (a call cycle, a call that does not
type-check) has no β, and no statement here is about it.
(L3) excludes stores where the runtime would stop while choosing the rule
(there "rule j is active" and "g1 has a solution" are not what the encoding
computes).  The guards are evaluated exactly (encode/symbolic.py, with lists
of symbolic items, encode/parametric.py); a query that is unsat only because
a recursive relation was cut at the unfolding depth is no theorem.

(M) is not needed for the implication above.  It is there so that premises
can be discharged by induction on the length of the list: the rule's own
procedure occurs among its premises only on strictly shorter lists, so the
premises of P's rules for lists of length n are contracts of other
procedures and of P on lists of length < n.

What the theorem does not say: it does not prove H; each H is a premise,
named in the theorem (:mod:`tr_proofs.kernel.ranking` proves an H in one
kernel theory, and :func:`instance_regression` then discharges it).  With H for every call, it gives regression for every
rule that calls a procedure, for every list up to length N; it says nothing
about lists longer than N (the symbolic lists have lengths 0 … N) and
nothing about rules whose action is a primitive action (physics progress
proves those per instance).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
import z3

from ..diagnostics import RuleError, SoundnessError, UnsupportedError
from ..encode.parametric import (FALSE, ListEvaluator, Sorts, ZVal, conj, disj, goal_of, instantiate, list_item_type, neg,
                                 condition_vars, has_symbolic, percept_stores, refuse_unmodelled, symbolic_calls,
                                 terms_equal)
from ..lang import ast as A
from ..lang import formula as L
from ..lang.printer import print_formula, print_term
from .oracle import SolverQuery, SolverSettings, discharge
from .rules import Failure
from .theorem import _KERNEL, Check, Theorem
from .theory import kernel_theory

_KERNEL_MODULAR = object()  # held by this module's rule only


@dataclass(frozen=True)
class Premise:
    """A named premise of a modular theorem: the contract of a called procedure."""

    name: str
    formula: L.Formula

    def show(self) -> str:
        return f"({self.name}) {print_formula(self.formula)}"


class ModularTheorem:
    """``for every v̄ (lists of at most max_length items): premises ⇒ statement``
    about every consistent trace of any theory over the program whose
    fingerprint it carries.  Created only by :func:`callee_goal_regression`."""

    __slots__ = ("program_path", "fingerprint", "procedure", "rule", "max_length", "statement", "premises",
                 "labels", "checks", "measure", "item_type", "distinct_covered", "_sealed")

    def __init__(self, token, *, program_path: str, fingerprint: str, procedure: A.Term, rule: int, max_length: int,
                 statement: L.Formula, premises: tuple[Premise, ...], labels: tuple[str, ...],
                 checks: tuple[Check, ...], measure: str, item_type: "str | None", distinct_covered: bool):
        if token is not _KERNEL_MODULAR:
            raise SoundnessError("modular theorems are created by the kernel's modular rule only")
        if not premises:
            raise SoundnessError("a modular regression rests on the contract of its callee: no premise given")
        for name, value in (("program_path", program_path), ("fingerprint", fingerprint), ("procedure", procedure),
                            ("rule", rule), ("max_length", max_length), ("statement", statement),
                            ("premises", premises), ("labels", labels), ("checks", checks), ("measure", measure),
                            ("item_type", item_type), ("distinct_covered", distinct_covered)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_sealed", True)

    def __setattr__(self, name, value):
        raise SoundnessError("theorems are immutable")

    def render(self) -> str:
        lines = [f"for every {self.parameters()}:",
                 f"  {' & '.join(p.name for p in self.premises)}  =>  {print_formula(self.statement)}",
                 "  premises:"]
        lines += [f"    {p.show()}" for p in self.premises]
        lines.append(f"  assumptions used: {', '.join(self.labels)}")
        if self.measure:
            lines.append(f"  measure: {self.measure}")
        return "\n".join(lines)

    def parameters(self) -> str:
        if self.item_type is None:
            return f"call {print_term(self.procedure)} (every value of its parameters)"
        text = f"call {print_term(self.procedure)} whose list has at most {self.max_length} items of type {self.item_type}"
        if self.distinct_covered:
            text += f" (so every list of distinct {self.item_type} values)"
        return text

    def to_json(self) -> dict:
        return {"procedure": print_term(self.procedure), "rule": self.rule, "max_length": self.max_length,
                "statement": print_formula(self.statement),
                "premises": [{"name": p.name, "formula": print_formula(p.formula)} for p in self.premises],
                "assumptions_used": list(self.labels), "measure": self.measure,
                "item_type": self.item_type, "every_distinct_list": self.distinct_covered,
                "checks": [{"description": c.description, "seconds": round(c.seconds, 3)} for c in self.checks]}


def program_fingerprint(theory) -> str:
    h = hashlib.sha256()
    for module in theory.modules:
        h.update(module.path.encode())
        h.update(b"\0")
        h.update((module.span.source.text if module.span is not None else "").encode())
        h.update(b"\0")
    return h.hexdigest()[:16]


def callee_goal(program, call: A.Term) -> A.Condition:
    """g1 of the call: the guard of the first rule of the called procedure
    with its parameters replaced by the call's arguments, capture-avoiding.
    The guard's free variables that are not parameters (local to the guard,
    read existentially) and that the arguments also use are renamed first;
    its ``forall``/``exists`` variables that the arguments use are renamed by
    the substitution itself (:func:`~tr_proofs.lang.formula.substitute_condition_capture_free`),
    so that no variable of the call is captured: q(X)'s goal
    ``forall W (on(W, X) => W = b2)`` for the call q(W) is
    ``forall W1 (on(W1, W) => W1 = b2)``."""
    callee = program.procedures[A.call_key(call)[0]].definition
    guard = callee.rules[0].guard
    params = {p.name for p in callee.params if isinstance(p, A.Var)}
    used = {n for a in A.head_args(call) for n in A.term_vars(a)}
    taken = used | L.variable_names(guard) | params
    renaming = {}
    for n in dict.fromkeys(condition_vars(guard)):
        if n not in params and n in used:
            new = L.fresh_name(n + "_", taken)
            renaming[n] = A.Var(new)
            taken.add(new)
    if renaming:
        guard = L.substitute_condition_capture_free(guard, renaming)
    return L.substitute_condition_capture_free(guard, {p.name: a for p, a in zip(callee.params, A.head_args(call))
                                                       if isinstance(p, A.Var)})


def contract_formula(call: A.Term, goal: A.Condition) -> L.Formula:
    """H(D) = G((do D W bel g) ⇒ F bel g)."""
    bel = L.Bel(goal)
    return L.Always(L.Implies(L.Unless(L.Do(call), bel), L.Eventually(bel)))


def callee_goal_regression(theory, procedure: str, rule: int, max_length: int,
                           settings: SolverSettings = SolverSettings()) -> "ModularTheorem | Failure":
    """The modular regression of rule ``rule`` of ``procedure`` for every call
    whose list parameter has at most ``max_length`` items (the module
    docstring states the rule and its soundness); a Failure (with the
    countermodel: the list and the belief stores) when the query is not unsat
    or holds only on a cut unfolding, or when (M) fails."""
    program = theory.program
    info = program.procedures.get(procedure)
    if info is None or info.definition is None:
        raise RuleError("modular regression", f"{procedure} is not a procedure of the program")
    proc = info.definition
    if not 2 <= rule <= len(proc.rules):
        raise RuleError("modular regression", f"{procedure} has rules 1 to {len(proc.rules)}; regression is for rules 2 and after")
    if max_length < 0:
        raise RuleError("modular regression", f"a list length bound must be at least 0, not {max_length}")
    the_rule = proc.rules[rule - 1]
    act = the_rule.action
    if act is None or act.timed is not None or len(act.items) != 1 or the_rule.pp:
        raise RuleError("modular regression", f"rule {rule} of {procedure} does not call one procedure")
    item = act.items[0]
    callee = A.call_key(item)[0]
    if callee not in program.procedures:
        raise RuleError("modular regression", f"rule {rule} of {procedure} calls the primitive action {print_term(item)}: "
                        "physics progress, per instance, applies to it")
    refuse_unmodelled(proc)
    callee_def = program.procedures[callee].definition
    if callee_def is None or not callee_def.rules:
        raise UnsupportedError(f"{callee}: a procedure without rules", item.span if hasattr(item, "span") else None)

    sorts = Sorts(program)
    ev = ListEvaluator(program, sorts, depth_limit=4 * max_length + 8)
    s1, s2 = percept_stores(program, sorts, 2)
    keep = frozenset(A.term_vars(item))
    violations = []
    shapes = []
    measure_problems = []
    for sc in symbolic_calls(program, sorts, procedure, max_length):
        with ev.recording_raises() as raises:
            def active(ps):
                sols_j = None
                parts = []
                for i, r in enumerate(proc.rules[:rule], start=1):
                    sols = ev.solve(r.guard, ps, sc.params, keep=keep if i == rule else frozenset())
                    held = disj(s.constraint for s in sols)
                    if i < rule:
                        parts.append(neg(held))
                    else:
                        parts.append(held)
                        sols_j = sols
                return conj(*parts), sols_j

            act1, sols1 = active(s1)
            act2, sols2 = active(s2)
            calls1 = [instantiate(item, s.bindings, the_rule.span) for s in sols1]
            calls2 = [instantiate(item, s.bindings, the_rule.span) for s in sols2]
            goals = [goal_of(ev, program, d, s1, the_rule.span)[0] for d in calls1]
        if callee == procedure:
            for d in calls1:
                n_caller = sc.lengths[0] if sc.lengths else None
                lists = [a for a in getattr(d, "args", ()) if isinstance(a, A.ListTerm)]
                if n_caller is None or len(lists) != 1 or len(lists[0].items) >= n_caller:
                    measure_problems.append(f"for a list of {n_caller} items rule {rule} calls {print_term(item)} "
                                            f"with {len(lists[0].items) if lists else 'no'} list items")
        l2 = disj(conj(s.constraint, g) for s, g in zip(sols1, goals))
        l1 = disj(conj(s.constraint, t.constraint, neg(ev.value_equal(d, e)))
                  for s, d in zip(sols1, calls1) for t, e in zip(sols2, calls2))
        l3 = disj(r.constraint for r in raises)
        parts = (("(L2) the callee's goal holds where the rule is active", conj(act1, l2)),
                 ("(L1) the call differs between two stores where the rule is active", conj(act1, act2, l1)),
                 ("(L3) a guard may stop with a run-time error", l3))
        v = conj(*sc.constraints, disj([c for _w, c in parts]))
        violations.append(v)
        shapes.append((sc, parts))
    q = SolverQuery(f"rule {rule} of {procedure}: active rule and goal of {print_term(item)} exclude each other "
                    f"(lists of 0..{max_length} items)")
    q.goal.append(disj(violations) if violations else FALSE)
    verdict = discharge(q, settings)
    checks = (Check(q.description, verdict.labels_used, verdict.seconds),)
    if not verdict.unsat:
        why = f"the query is {verdict.status}"
        if verdict.model is not None:
            why = _decode(verdict.model, sorts, shapes, violations, s1, s2)
        return Failure(why, verdict, list(checks))
    if ev.bounded:
        return Failure(f"unsat only with the relations {', '.join(sorted(ev.bounded))} cut at depth {ev.depth_limit}",
                       None, list(checks), bounded=True)
    if measure_problems:
        return Failure("(M) fails: the recursive call is not on a shorter list: " + "; ".join(measure_problems), None, list(checks))
    head = A.Compound(procedure, tuple(proc.params)) if proc.params else A.Atom(procedure)
    goal_cond = callee_goal(program, item)
    premise = Premise(f"contract {print_term(item)}", contract_formula(item, goal_cond))
    active_f = L.Active(head, rule)
    statement = L.Always(L.Implies(active_f, L.Eventually(L.Not(active_f))))
    item_type = list_item_type(program, procedure)
    measure = (f"{print_term(item)} is on a shorter list than {print_term(head)}" if callee == procedure else "")
    return ModularTheorem(_KERNEL_MODULAR, program_path=theory.path, fingerprint=program_fingerprint(theory),
                          procedure=head, rule=rule, max_length=max_length, statement=statement, premises=(premise,),
                          labels=("(Action)",), checks=checks, measure=measure, item_type=item_type,
                          distinct_covered=item_type is not None and max_length >= len(sorts.info(item_type).values))


def _decode(model, sorts, shapes, violations, s1, s2) -> str:
    """The countermodel in TeleoR words: the call and the two belief stores."""
    for (sc, parts), v in zip(shapes, violations):
        if z3.is_true(model.eval(v, model_completion=True)):
            failed = "; ".join(w for w, c in parts if z3.is_true(model.eval(c, model_completion=True)))
            values = {}
            for x, t in sc.constants:
                values[str(x)] = sorts.decode(model.eval(x, model_completion=True), t)

            def ground(val):
                if isinstance(val, ZVal):
                    return values.get(str(val.expr), A.Atom("?"))
                if isinstance(val, A.ListTerm):
                    return A.ListTerm(tuple(ground(i) for i in val.items))
                if isinstance(val, A.Compound):
                    return A.Compound(val.functor, tuple(ground(a) for a in val.args))
                return val

            call = ground(sc.call)
            mentioned = set()
            for v in values.values():
                mentioned.add(print_term(v))
            return (f"{failed}: {print_term(call)} with the belief store {_facts(s1.decode(model), mentioned)}"
                    f" (and, as the second store, {_facts(s2.decode(model), mentioned)})")
    return "no shape of the call is falsified by the model"


def _facts(facts, mentioned, most: int = 12) -> str:
    """The facts of a countermodel's store that mention a value of the call
    (a store over 16 blocks has hundreds of facts), at most ``most``."""
    shown = [print_term(f) for f in facts if any(print_term(a) in mentioned for a in getattr(f, "args", ()))]
    if not shown:
        return "{} (no fact about the call's values)"
    more = len(shown) - most
    return "{" + ", ".join(shown[:most]) + (f", ... ({more} more)" if more > 0 else "") + "}"


# ------------------------------------------------------------ one instance

def instance_regression(mt: ModularTheorem, kt, call: A.Term, contract) -> Theorem:
    """A modular theorem, for one ground call of the kernel theory's program,
    with its premise proved::

          for every v̄:  H(D(v̄)) ⇒ G(active(P(v̄), j) ⇒ F ¬active(P(v̄), j))      (modular)
          T, C ⊢ H(D(a)) (closed, about every trace)
        ─────────────────────────────────────────────────────────────────────  instance
          T, C ⊢ G(active(P(a), j) ⇒ F ¬active(P(a), j))

    Side conditions, each raised as a RuleError when it fails: the modular
    theorem is about this program (the same source files: the fingerprint);
    ``a`` is in its range (a list of at most ``max_length`` values of its
    type); ``contract`` is a closed theorem of this kernel theory that states
    H(D(a)) exactly, with D(a) the call rule j makes for ``a`` (computed here,
    by the same evaluation as the modular rule, not taken from the caller).
    Soundness: every trace of T running C is a trace of the program, on which
    the modular theorem's implication holds for v̄ = a (its statement is about
    any trace of any theory over the program); the premise gives its
    antecedent."""
    if not isinstance(mt, ModularTheorem):
        raise SoundnessError("the modular premise is not a modular theorem")
    kt = kernel_theory(kt)
    if not isinstance(contract, Theorem) or contract.origin is not kt or not contract.closed or contract.exists:
        raise RuleError("instance", "the contract must be a closed theorem about every trace of this kernel theory")
    if program_fingerprint(kt.theory) != mt.fingerprint:
        raise RuleError("instance", "the modular theorem is about another program (its source files differ)")
    program = kt.theory.program
    name, arity = A.call_key(call)
    if name != A.call_key(mt.procedure)[0] or arity != len(A.head_args(mt.procedure)):
        raise RuleError("instance", f"{print_term(call)} is not a call of {print_term(mt.procedure)}")
    proc = program.procedures[name].definition
    sorts = Sorts(program)
    params = {}
    info = program.procedures[name]
    for p, sp, a in zip(proc.params, info.sig.params, A.head_args(call)):
        t = sp.type.type if isinstance(sp.type, A.ModedType) else sp.type
        if isinstance(t, A.TypeName) and t.name == "list" and len(t.args) == 1:
            if not isinstance(a, A.ListTerm) or a.tail is not None or len(a.items) > mt.max_length:
                raise RuleError("instance", f"{print_term(a)} is not a list of at most {mt.max_length} items")
            items, tname = a.items, t.args[0].name
        else:
            items, tname = (a,), t.name
        if not all(A.is_ground(x) and any(terms_equal(x, v) for v in sorts.info(tname).values) for x in items):
            raise RuleError("instance", f"{print_term(a)}: a value outside the type {tname}")
        params[p.name] = a
    calls = rule_calls(program, proc, mt.rule, params, mt.max_length, call)
    if len(calls) != 1:
        raise RuleError("instance", f"rule {mt.rule} of {print_term(call)} makes {len(calls)} different calls, not one")
    (d,) = calls
    goal = callee_goal(program, d)
    if contract.formula != contract_formula(d, goal):
        raise RuleError("instance", f"the contract states {print_formula(contract.formula)}, not "
                        f"{print_formula(contract_formula(d, goal))}")
    active = L.Active(call, mt.rule)
    statement = L.Always(L.Implies(active, L.Eventually(L.Not(active))))
    return Theorem(_KERNEL, kt, statement, rule=f"modular regression of rule {mt.rule} of {print_term(mt.procedure)} (instance)",
                   premises=(contract,), labels=mt.labels)



def rule_calls(program, proc: A.Procedure, rule_no: int, params: dict, max_length: int, call: A.Term) -> list:
    """The calls rule ``rule_no`` of ``proc`` makes for the ground parameter
    values ``params`` in some belief store (each distinct call once); a
    RuleError when one depends on the store.  The instance rule takes the
    call its contract must be about from here."""
    sorts = Sorts(program)
    rule = proc.rules[rule_no - 1]
    item = rule.action.items[0]
    ev = ListEvaluator(program, sorts, depth_limit=4 * max_length + 8)
    (ps,) = percept_stores(program, sorts, 1)
    calls = []
    for s in ev.solve(rule.guard, ps, params, keep=frozenset(A.term_vars(item))):
        d = instantiate(item, s.bindings, rule.span)
        if not A.is_ground(d) or has_symbolic(d):
            raise RuleError("instance", f"rule {rule_no}'s call for {print_term(call)} is not determined by the call")
        if not any(print_term(d) == print_term(c) for c in calls):
            calls.append(d)
    return calls
