"""Unconditional regression of a recursive procedure's calling rules (a strategy).

:mod:`tr_proofs.kernel.modular` proves, for every list, that rule j of a
procedure P regresses *if* the call D it makes meets its contract.  This
strategy discharges those contracts in one kernel theory (a theory and its
task), so that the regressions of the task's chain of P calls hold with no
premise left:

* a call of another procedure (a *leaf*: ``unpile(2)``, ``move_to_block(5, 9)``)
  gets its contract from the kernel's ranked-contract rule
  (:mod:`tr_proofs.kernel.ranking`) with the primitive actions as modes, each
  mode's progress proved by physics progress, and the measure the caller
  gives; the order of the action kinds is searched here (the kernel checks
  the order it is given);
* a call of P itself (``makeTower([5, 9, 6])``) gets its contract from the same
  rule with P's rules 2 … n as modes, each mode's progress being the instance
  of the modular theorem for that rule, from the contract of the call the
  rule makes there: proved first, shorter lists first.

Nothing here decides "proved": every theorem comes from a kernel rule, and a
contract that cannot be proved leaves the rules that need it conditional.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field
from typing import Optional, Sequence

from ..diagnostics import InputError, RuleError
from ..kernel.modular import ModularTheorem, callee_goal_regression, instance_regression, rule_calls
from ..kernel.oracle import SolverSettings
from ..kernel.ranking import ranked_contract, ranked_progress
from ..kernel.rules import Failure, dead_rule_regression, physics_progress, state_validity
from ..kernel.theorem import Theorem
from ..lang import ast as A
from ..lang import formula as L
from ..lang.printer import print_term


@dataclass(frozen=True)
class MeasureSpec:
    """``PROC(X1, ..) : ITEM ; ITEM ...`` with ITEM ``[for V: TYPE.] FORMULA``:
    for a call of PROC, the measure is the list of the items' formulas with
    the parameters replaced by the call's arguments, an item with ``for``
    once for each value of TYPE.  Input to the strategy, not trusted: the
    kernel's rule checks whatever measure it is given."""

    procedure: str
    params: tuple[str, ...]
    items: tuple[tuple[Optional[tuple[str, str]], str], ...]
    text: str


def parse_measure(program, text: str) -> MeasureSpec:
    head, sep, body = text.partition(":")
    where = f"--measure {text!r}"
    if not sep or not body.strip():
        raise InputError.at(None, f"{where}: write PROC(X, ..): FORMULA; FORMULA ...",
                            "e.g. 'move_to_table(B): for Y: block. bel holding(Y); for Y: block. bel on(Y, _)'")
    m = re.fullmatch(r"\s*([a-z][A-Za-z0-9_]*)\s*(?:\(([^)]*)\))?\s*", head)
    if m is None:
        raise InputError.at(None, f"{where}: {head.strip()!r} is not a procedure head PROC(X, ..)")
    name, params = m.group(1), tuple(x.strip() for x in (m.group(2) or "").split(",") if x.strip())
    info = program.procedures.get(name)
    if info is None or info.definition is None:
        raise InputError.at(None, f"{where}: {name} is not a procedure of the program")
    if len(params) != len(info.definition.params) or not all(re.fullmatch(r"[A-Z_][A-Za-z0-9_]*", x) for x in params):
        raise InputError.at(None, f"{where}: {name} takes {len(info.definition.params)} parameters; name each with a variable")
    items = []
    for raw in body.split(";"):
        raw = raw.strip()
        if not raw:
            continue
        fm = re.fullmatch(r"for\s+([A-Z_][A-Za-z0-9_]*)\s*:\s*([a-z][A-Za-z0-9_]*)\s*\.(.*)", raw, re.S)
        if fm:
            if fm.group(2) not in program.types:
                raise InputError.at(None, f"{where}: {fm.group(2)} is not a type of the program")
            items.append(((fm.group(1), fm.group(2)), fm.group(3).strip()))
        else:
            items.append((None, raw))
    return MeasureSpec(name, params, tuple(items), text.strip())


def measure_for(theory, spec: Optional[MeasureSpec], call: A.Term) -> list:
    """The measure's formulas for one ground call (parsed and resolved
    against the theory, as ``--ltl`` is)."""
    from ..encode.sorts import Sorts
    from ..logic.resolve import resolve_property
    from ..syntax.parser import parse_formula

    if spec is None:
        return []
    values = dict(zip(spec.params, (print_term(a) for a in A.head_args(call))))
    sorts = Sorts(theory.program)
    out = []
    for binder, text in spec.items:
        choices = [{}] if binder is None else [{binder[0]: print_term(v)} for v in sorts.info(binder[1]).values]
        for extra in choices:
            names = {**values, **extra}
            ground = re.sub(r"\b[A-Z_][A-Za-z0-9_]*\b", lambda x: names.get(x.group(0), x.group(0)), text)
            f = resolve_property(theory, parse_formula(ground, "--measure"))
            if L.is_temporal(f):
                raise InputError.at(f.span if hasattr(f, "span") else None,
                                    f"--measure: {ground.strip()!r} is temporal; a measure counts state formulas")
            out.append(f)
    return out


@dataclass
class Outcome:
    """What the strategy established in one kernel theory."""

    contracts: dict = field(default_factory=dict)      # printed call -> Theorem | Failure
    regressions: dict = field(default_factory=dict)    # (printed call, rule) -> Theorem | Failure | str
    modular: dict = field(default_factory=dict)        # rule -> ModularTheorem | Failure
    modes: dict = field(default_factory=dict)          # printed action -> Theorem | Failure
    leaf_rules: dict = field(default_factory=dict)     # (printed leaf call, rule) -> Theorem | Failure


def action_modes(kt, settings: SolverSettings) -> dict:
    """For each ground primitive action the encoding can do: a progress
    theorem G(do a ⇒ F ¬do a), by the first physics assumption that proves
    it, or by the action never being done; a Failure when neither."""
    enc = kt.encoding()
    program = kt.theory.program
    seen = {}
    for t in enc.state(0).templates:
        if t.functor not in program.actions:
            continue
        a = A.Compound(t.functor, tuple(t.args))
        seen.setdefault(print_term(a), a)
    physics = [x.tag.strip("()") for x in kt.theory.assumptions if x.kind == "physics"]
    out = {}
    for shown, a in seen.items():
        do = L.Do(a)
        never = state_validity(kt, L.Not(do), settings)
        if isinstance(never, Theorem):
            out[shown] = dead_rule_regression(never, do)
            continue
        last = Failure(f"no physics assumption proves that {shown} ends")
        for label in _preferred(physics, a):
            r = physics_progress(kt, label, do, settings=settings)
            if isinstance(r, Theorem):
                last = r
                break
        out[shown] = last
    return out


def _preferred(labels, action):
    """Physics labels, those whose name holds the action's arguments
    (``p_lift_2`` for ``pickup(2)``) first: a search order only."""
    args = [print_term(x) for x in A.head_args(action)]
    return sorted(labels, key=lambda label: -sum(1 for x in args if x in label.split("_")))


def leaf_contract(kt, call: A.Term, modes: dict, measure: Sequence[L.Formula],
                  settings: SolverSettings) -> "Theorem | Failure":
    """The contract of ``call`` by the ranked-contract rule over the proved
    action modes, trying each order of the action kinds."""
    proved = {k: v for k, v in modes.items() if isinstance(v, Theorem)}
    kinds = list(dict.fromkeys(k.split("(")[0] for k in proved))
    last: "Theorem | Failure" = Failure("no action mode is proved")
    for order in itertools.permutations(kinds):
        ths = [proved[k] for kind in order for k in proved if k.split("(")[0] == kind]
        r = ranked_contract(kt, call, ths, measure, settings)
        if isinstance(r, Theorem):
            return r
        last = r
        if "(cover)" in r.reason:
            return r
    return last


def chain_calls(program, task: A.Term, procedure: str) -> list:
    """The calls of ``procedure`` that its recursive rules reach from the
    task, the task first: makeTower([2, 5, 9, 6]), makeTower([5, 9, 6]), ..."""
    out = []
    call = task
    while A.call_key(call)[0] == procedure and not any(print_term(call) == print_term(c) for c in out):
        out.append(call)
        args = A.head_args(call)
        lists = [a for a in args if isinstance(a, A.ListTerm) and a.tail is None]
        if len(lists) != 1 or not lists[0].items:
            break
        call = A.Compound(procedure, tuple(A.ListTerm(lists[0].items[1:]) if a is lists[0] else a for a in args))
    return out


def unconditional(kt, procedure: str, max_length: int, measures: dict,
                  settings: SolverSettings = SolverSettings()) -> Outcome:
    """The regressions of rules 2 … n of every call of ``procedure`` on the
    task's chain, with their callees' contracts proved (the module docstring)."""
    program = kt.theory.program
    proc = program.procedures[procedure].definition
    outcome = Outcome()
    for j in range(2, len(proc.rules) + 1):
        act = proc.rules[j - 1].action
        if act is None or act.timed is not None or len(act.items) != 1 or A.call_key(act.items[0])[0] not in program.procedures:
            continue
        outcome.modular[j] = callee_goal_regression(kt.theory, procedure, j, max_length, settings)
    outcome.modes = action_modes(kt, settings)

    def contract(d: A.Term) -> "Theorem | Failure":
        key = print_term(d)
        if key not in outcome.contracts:
            if A.call_key(d)[0] == procedure:
                outcome.contracts[key] = Failure(f"{key} is not on the task's chain, or is later in it")
            else:
                spec = measures.get(A.call_key(d)[0])
                outcome.contracts[key] = leaf_contract(kt, d, outcome.modes, measure_for(kt.theory, spec, d), settings)
        return outcome.contracts[key]

    def leaf_rules(d: A.Term, th: Theorem) -> None:
        """The calling rules of a leaf call whose contract is proved: ranked
        progress over the same modes, in the order its contract used."""
        leaf = program.procedures[A.call_key(d)[0]].definition
        measure = measure_for(kt.theory, measures.get(A.call_key(d)[0]), d)
        for j in range(2, len(leaf.rules) + 1):
            act = leaf.rules[j - 1].action
            if act is None or len(act.items) != 1 or A.call_key(act.items[0])[0] not in program.procedures:
                continue
            outcome.leaf_rules[(print_term(d), j)] = ranked_progress(kt, L.Active(d, j), th.premises, measure, settings)

    for call in reversed(chain_calls(program, kt.task, procedure)):
        params = {p.name: a for p, a in zip(proc.params, A.head_args(call)) if isinstance(p, A.Var)}
        for j, mt in outcome.modular.items():
            if not isinstance(mt, ModularTheorem):
                outcome.regressions[(print_term(call), j)] = mt
                continue
            try:
                calls = rule_calls(program, proc, j, params, max_length, call)
            except RuleError as exc:
                outcome.regressions[(print_term(call), j)] = Failure(str(exc))
                continue
            if len(calls) != 1:
                outcome.regressions[(print_term(call), j)] = "never active" if not calls else Failure(
                    f"rule {j} makes {len(calls)} calls")
                continue
            c = contract(calls[0])
            if not isinstance(c, Theorem):
                outcome.regressions[(print_term(call), j)] = Failure(
                    f"the contract of {print_term(calls[0])} is not proved: {c.reason}")
                continue
            try:
                outcome.regressions[(print_term(call), j)] = instance_regression(mt, kt, call, c)
            except RuleError as exc:  # the call is outside the modular theorem (a list longer than max_length)
                outcome.regressions[(print_term(call), j)] = Failure(str(exc))
        for j in range(2, len(proc.rules) + 1):
            key = (print_term(call), j)
            if not isinstance(outcome.regressions.get(key), Theorem):
                active = L.Active(call, j)
                dead = state_validity(kt, L.Not(active), settings)
                if isinstance(dead, Theorem):
                    outcome.regressions[key] = dead_rule_regression(dead, active)
                elif key not in outcome.regressions:
                    outcome.regressions[key] = Failure(f"rule {j} does not call a procedure: outside this strategy")
        for key, th in list(outcome.contracts.items()):
            if isinstance(th, Theorem) and key.split("(")[0] != procedure and not any(k[0] == key for k in outcome.leaf_rules):
                leaf_rules(th_call(th), th)
        progress = [outcome.regressions[(print_term(call), j)] for j in range(2, len(proc.rules) + 1)]
        progress = [th for th in progress if isinstance(th, Theorem)]
        if progress:
            outcome.contracts[print_term(call)] = ranked_contract(kt, call, progress,
                                                                  measure_for(kt.theory, measures.get(procedure), call), settings)
        else:
            outcome.contracts[print_term(call)] = Failure("no rule's regression is proved")
    return outcome


def th_call(contract: Theorem) -> A.Term:
    """D of a contract theorem G((do D W bel g) ⇒ F bel g)."""
    return contract.formula.arg.left.left.action
