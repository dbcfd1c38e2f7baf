"""A callee's contract, proved by a lexicographic ranking over progress modes.

:mod:`tr_proofs.kernel.modular` proves a rule's regression from the
*contract* of the procedure its action calls::

    H(D)  =  G((do D W bel g) ⇒ F bel g)        g: the guard of D's first rule

This module proves such a contract for one ground call D of a kernel theory
T, C (task C).  Its premises are progress theorems about *modes* Q_1 … Q_K
(state formulas: ``active(D, j)`` for D's rules j ≥ 2, or ``do a`` for the
primitive actions a that D's evaluation can end in), and a *measure*: a list
of state formulas M_1 … M_n whose count of true ones, m, is the first
component of the rank; the second is the index of the first mode that holds::

      T, C ⊢ G(Q_k ⇒ F ¬Q_k)   for k = 1 … K                 (progress)
      Cons(0)    ⊨ do D ∧ ¬bel g ⇒ Q_1 ∨ … ∨ Q_K            (cover)
      Cons(0..1) ⊨ (do D ∧ ¬bel g)@0 ∧ (do D ∧ ¬bel g)@1
                     ⇒ (m@1, k@1) ≤lex (m@0, k@0)            (rank)
    ──────────────────────────────────────────────────────────  ranked contract
      T, C ⊢ G((do D W bel g) ⇒ F bel g)

with m@s = |{i : M_i holds at s}| and k@s = min{k : Q_k holds at s}; (cover)
and (rank) are one Z3 query each (unsat), on the theory's unrestricted
encoding (Cons(0..1) is two consecutive states with the window assumptions
between them, as in the k-induction step).

Soundness.  Take a consistent trace and i where (do D W bel g) holds, and
suppose ``bel g`` held at no s ≥ i.  Then the weak until gives ``do D`` at
every s ≥ i, so every state from i is in the region do D ∧ ¬bel g; (cover)
gives k@s ≤ K there, and any two consecutive states of a consistent trace
satisfy Cons(0..1), so by (rank) the pairs (m@s, k@s) never increase
lexicographically.  They range over {0 … n} × {1 … K}, a finite (so
well-founded) order, so they are constant from some p on: k@s = k* for every
s ≥ p, so Q_{k*} holds at every s ≥ p.  The progress premise for k* gives,
at p, some s ≥ p with ¬Q_{k*}: a contradiction.  So F bel g from i.

:func:`ranked_progress` is the same rule with any state formula R in the
place of ``do D ∧ ¬bel g``, concluding G(R ⇒ F ¬R): with R = active(C, j)
it proves a calling rule's regression with no Spacer (rule 2 of
``unpile(2)``, whose call depends on the store, is out of the modular rule's
reach).

In the tower world the measure is "how many blocks are off the table" and
the modes are the arm's actions, put_on_table first, pickup last: a put-down
onto the table lowers m; a pickup keeps m and is followed by a put-down
(a lower mode); a world that puts blocks back for ever makes m increase, and
(rank) fails with the two states as countermodel.  For ``makeTower(L)`` the
modes are its rules 2 … 5 (their regressions come from the modular theorem
and the contracts of the calls they make, shorter lists first: the
induction on the list's length is the order in which the theorems are
built, each from theorems that already exist), and the measure is empty:
the active rule only goes down.
"""

from __future__ import annotations

from typing import Sequence

import z3

from ..diagnostics import RuleError, SoundnessError
from ..encode.bmc import TraceEncoder
from ..lang import ast as A
from ..lang import formula as L
from ..lang.printer import print_formula, print_term
from ..logic.shapes import negate
from .modular import callee_goal, contract_formula
from .oracle import SolverQuery, SolverSettings
from .rules import Failure, Premises, _restricted, _with_bounds
from .theorem import _KERNEL, Theorem
from .theory import KernelTheory, kernel_theory


def progress_mode(th: Theorem) -> L.Formula:
    """Q of a closed progress theorem G(Q ⇒ F ¬Q) about every trace."""
    if not isinstance(th, Theorem):
        raise SoundnessError("a mode's progress premise is not a theorem")
    if not th.closed or th.exists:
        raise RuleError("ranked contract", "a progress premise must be a closed theorem about every trace")
    f = th.formula
    if not (isinstance(f, L.Always) and isinstance(f.arg, L.Implies) and isinstance(f.arg.right, L.Eventually)):
        raise RuleError("ranked contract", f"the premise {print_formula(f)} is not G(Q => F not Q)")
    q = f.arg.left
    if f.arg.right.arg not in (L.Not(q), negate(q)) or L.is_temporal(q):
        raise RuleError("ranked contract", f"the premise {print_formula(f)} is not G(Q => F not Q) for a state formula Q")
    return q


def ranked_contract(kt: KernelTheory, call: A.Term, progress: Sequence[Theorem], measure: Sequence[L.Formula] = (),
                    settings: SolverSettings = SolverSettings()) -> "Theorem | Failure":
    """T, C ⊢ G((do D W bel g) ⇒ F bel g) for the ground procedure call D =
    ``call`` (the module docstring states the rule and its soundness); a
    Failure naming the premise (cover or rank) whose query is not unsat, with
    Z3's countermodel, or the encoding's restriction."""
    kt = kernel_theory(kt)
    program = kt.theory.program
    info = program.procedures.get(A.call_key(call)[0])
    if info is None or info.definition is None or not info.definition.rules:
        raise RuleError("ranked contract", f"{print_term(call)} is not a call of a procedure with rules")
    if not A.is_ground(call):
        raise RuleError("ranked contract", f"{print_term(call)} is not a ground call")
    goal = callee_goal(program, call)
    region = L.And(L.Do(call), L.Not(L.Bel(goal)))
    done = _ranked(kt, region, f"{print_term(call)} is done and its goal not believed", progress, measure, settings)
    if isinstance(done, Failure):
        return done
    checks, labels, note = done
    return Theorem(_KERNEL, kt, contract_formula(call, goal), rule=f"ranked contract of {print_term(call)}",
                   premises=tuple(progress), labels=labels, checks=checks, note=note)


def ranked_progress(kt: KernelTheory, region: L.Formula, progress: Sequence[Theorem],
                    measure: Sequence[L.Formula] = (),
                    settings: SolverSettings = SolverSettings()) -> "Theorem | Failure":
    """T, C ⊢ G(R ⇒ F ¬R) for a state formula R = ``region`` (with R =
    active(C, j): the regression of rule j), by the same premises as the
    ranked contract with R in the place of ``do D ∧ ¬bel g``::

          T, C ⊢ G(Q_k ⇒ F ¬Q_k)   (k = 1 … K)
          Cons(0) ⊨ R ⇒ Q_1 ∨ … ∨ Q_K                               (cover)
          Cons(0..1) ⊨ R@0 ∧ R@1 ⇒ (m@1, k@1) ≤lex (m@0, k@0)       (rank)
        ─────────────────────────────────────────────────  ranked progress
          T, C ⊢ G(R ⇒ F ¬R)

    Soundness: if R held at every s ≥ i, the module docstring's argument
    (with R for the region) gives a mode Q_k that holds at every s ≥ p for
    some p, against its progress theorem."""
    kt = kernel_theory(kt)
    if L.is_temporal(region):
        raise RuleError("ranked progress", "the region R must be a state formula")
    done = _ranked(kt, region, print_formula(region), progress, measure, settings)
    if isinstance(done, Failure):
        return done
    checks, labels, note = done
    statement = L.Always(L.Implies(region, L.Eventually(negate(region))))
    return Theorem(_KERNEL, kt, statement, rule="ranked progress", premises=tuple(progress), labels=labels,
                   checks=checks, note=note)


def _ranked(kt: KernelTheory, region: L.Formula, shown: str, progress: Sequence[Theorem], measure: Sequence[L.Formula],
            settings: SolverSettings):
    """The (cover) and (rank) queries of both rules, over the region R:
    (checks, labels, note) when both are unsat on an unrestricted encoding,
    else the Failure."""
    if not progress:
        raise RuleError("ranked contract", "no progress premise: at least one mode is needed")
    modes = []
    for th in progress:
        if not isinstance(th, Theorem) or th.origin is not kt:
            raise SoundnessError("a progress premise is about another theory or task (another KernelTheory)")
        modes.append(progress_mode(th))
    for f in measure:
        if L.is_temporal(f):
            raise RuleError("ranked contract", f"the measure's formula {print_formula(f)} is temporal")
    encoding = kt.encoding()
    te = TraceEncoder(encoding)
    premises = Premises(settings)
    checks, labels, need = premises.checks, premises.labels, premises.need

    def inside(i: int) -> z3.BoolRef:
        return encoding.state_formula(region, i, {})

    def rank(i: int) -> tuple[z3.ArithRef, z3.ArithRef]:
        m = z3.Sum([z3.If(encoding.state_formula(f, i, {}), 1, 0) for f in measure]) if measure else z3.IntVal(0)
        k = z3.IntVal(len(modes) + 1)
        for index in range(len(modes), 0, -1):
            k = z3.If(encoding.state_formula(modes[index - 1], i, {}), index, k)
        return m, k

    q = SolverQuery(f"(cover) while {shown}, one of its {len(modes)} modes holds")
    te.add_state(q, 0)
    q.goal.append(z3.And(inside(0), *[z3.Not(encoding.state_formula(f, 0, {})) for f in modes]))
    failed = need(q)
    if failed:
        return failed
    q = SolverQuery(f"(rank) from one state to the next while {shown}, (measure, mode) does not go up")
    te.add_state(q, 0)
    te.add_state(q, 1)
    te.add_transition(q, 0, 1)
    (m0, k0), (m1, k1) = rank(0), rank(1)
    q.goal.append(z3.And(inside(0), inside(1), z3.Not(z3.Or(m1 < m0, z3.And(m1 == m0, k1 <= k0)))))
    failed = need(q)
    if failed:
        return failed
    bounded = _restricted(encoding)
    if bounded:
        return Failure(bounded, None, checks, bounded=True)
    note = (f"modes (in rank order): {', '.join(print_formula(f) for f in modes)}; measure: "
            + (f"how many of {', '.join(print_formula(f) for f in measure)} hold" if measure else "none"))
    return tuple(checks), _with_bounds(encoding, labels), note
