"""The kernel's rules for proof scripts: sequents ``x̄; Γ ⊢ φ @ p``.

Each rule takes theorems (and, where needed, the target context), checks that
it applies, and returns a new :class:`~tr_proofs.kernel.theorem.Theorem`; a
misuse raises :class:`~tr_proofs.diagnostics.RuleError`, naming the rule.  Premises may
have a smaller context than the conclusion (weakening is built in: every rule
checks ``premise context ⊆ conclusion context``).  Positions p, q are of one
sequence (states, or the environment sequence ε_0 ε′_0 ε_1 …); q ≥ p is
decided from the index bounds (:func:`~tr_proofs.kernel.sequent.geq`).

    Γ ⊢ φ@p  (φ@p ∈ Γ)                                           hypothesis
    Γ ⊢ φ@p  by Z3 on one or two symbolic states                 local
             (citing (init): states 0 and 1, with init at state 0)
    Γ ⊢ Gφ@p    q ≥ p   ⟹   Γ ⊢ φ@q                              G elimination
    j fresh, j ≥ p; Γ ⊢ φ@j   ⟹   Γ ⊢ Gφ@p                       G introduction (states)
    j fresh; Γ ⊢ φ@ε_j, φ@ε′_j (j ≥ i)   ⟹   Γ ⊢ Gφ@ε_i          G introduction (environment)
    j fresh; Γ ⊢ φ@ε′_j, φ@ε_{j+1} (j ≥ i)   ⟹   Γ ⊢ Gφ@ε′_i
    Γ, ψ@p ⊢ φ@p   ⟹   Γ ⊢ (ψ ⇒ φ)@p                             ⇒ introduction
    Γ ⊢ (ψ ⇒ φ)@p    Γ ⊢ ψ@p   ⟹   Γ ⊢ φ@p                       modus ponens
    Γ ⊢ φ@q    q ≥ p   ⟹   Γ ⊢ Fφ@p                              F introduction
    Γ ⊢ FP@p    j fresh; Γ, j ≥ p, P@j ⊢ f   ⟹   Γ ⊢ f           F elimination
    Γ, FP@p ⊢ f    Γ, G¬P@p ⊢ f   ⟹   Γ ⊢ f                      excluded middle (¬¬Q read as Q)
    Γ ⊢ FP@q    Γ ⊢ G¬P@p    q ≥ p   ⟹   Γ ⊢ f                   contradiction
    Γ ⊢ false@p   ⟹   Γ ⊢ f                                      ex falso
    Γ ⊢ GA@p   ⟹   Γ ⊢ (A W B)@p                                 W from G
    Γ ⊢ φ@p    Γ ⊢ G(φ ⇒ Xφ)@p   ⟹   Γ ⊢ Gφ@p                    induction
    Γ ⊢ h    Γ, h ⊢ f   ⟹   Γ ⊢ f                                cut
    ⊢ φ (a system or physics assumption, at state 0 or ε_0)      assumption
    T, C ⊢ Gφ (closed)   ⟹   Γ ⊢ Gφ@p                            suffix
    ⊢ f  admitted                                                sorry (counted, marked)
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Optional

import z3

from ..diagnostics import RuleError
from ..encode.state import INIT
from ..lang import formula as L
from ..logic.shapes import is_window, negate, window_assumption
from ..logic.theory import ACTION, FRAME
from .oracle import SolverQuery, SolverSettings, Verdict, discharge
from .sequent import ENV, STATE, AnyFact, Fact, Index, OrFact, Pos, Sequent, check_fact, geq
from .theorem import _KERNEL, Check, Theorem
from .theory import KernelTheory, kernel_theory


def _need(cond: bool, message: str) -> None:
    if not cond:
        raise RuleError(None, message)  # the rule's name is filled in by @_rule


def _rule(name: str):
    """Name the rule of a function for the RuleErrors raised in it."""
    def wrap(f):
        @functools.wraps(f)
        def run(*args, **kwargs):
            try:
                return f(*args, **kwargs)
            except RuleError as exc:
                if exc.rule is None:
                    exc.rule = name
                raise
        return run
    return wrap


def _theorem(kt: KernelTheory, seq: Sequent, rule: str, premises=(), labels=(), checks=(), note: str = "", admitted=False) -> Theorem:
    kernel_theory(kt)
    check_fact(seq.goal)
    for _, h in seq.hyps:
        check_fact(h)
    return Theorem(_KERNEL, kt, rule=rule, sequent=seq, premises=tuple(premises), labels=tuple(labels),
                   checks=tuple(checks), note=note, admitted=admitted)


def _premise(th: Theorem, target: Sequent, what: str) -> None:
    _need(isinstance(th, Theorem), f"{what}: the premise is not a theorem")
    _need(not th.exists, f"{what}: a witness cannot be a premise here")
    _need(th.sequent.context_leq(target), f"{what}: the premise has hypotheses or indices the conclusion lacks")


def _fresh(target: Sequent, j: str) -> None:
    _need(j not in target.mentioned_indices() and j not in target.index_names(), f"the index {j} is not fresh")


# -------------------------------------------------------------- structural


@_rule("hypothesis")
def hypothesis(kt: KernelTheory, target: Sequent, name: str) -> Theorem:
    fact = target.hyp(name)
    _need(fact is not None, f"no hypothesis {name}")
    _need(fact == target.goal, f"hypothesis {name} is not the goal")
    return _theorem(kt, target, "hypothesis")


@_rule("cut")
def cut(lemma: Theorem, body: Theorem, name: str) -> Theorem:
    """From Γ ⊢ h and Γ, h ⊢ f conclude Γ ⊢ f."""
    seq = body.sequent
    hyp = seq.hyp(name)
    _need(hyp is not None, f"cut: no hypothesis {name}")
    _need(hyp == lemma.sequent.goal, f"cut: hypothesis {name} is not what the lemma proves")
    rest = Sequent(seq.indices, tuple((n, f) for n, f in seq.hyps if n != name), seq.goal)
    _premise(lemma, rest, "cut")
    _need(not lemma.exists and not body.exists, "cut: witnesses cannot be cut")
    return _theorem(body.origin, rest, "cut", (lemma, body))


@_rule("⇒ introduction")
def imp_intro(body: Theorem, name: str) -> Theorem:
    seq = body.sequent
    hyp = seq.hyp(name)
    _need(isinstance(hyp, Fact), f"⇒ introduction: no hypothesis {name}")
    _need(hyp.pos == seq.goal.pos, "⇒ introduction: the hypothesis and the goal are at different positions")
    rest = Sequent(seq.indices, tuple((n, f) for n, f in seq.hyps if n != name), Fact(L.Implies(hyp.formula, seq.goal.formula), seq.goal.pos))
    return _theorem(body.origin, rest, "⇒ introduction", (body,))


@_rule("modus ponens")
def modus_ponens(target: Sequent, imp: Theorem, arg: Theorem) -> Theorem:
    _premise(imp, target, "modus ponens")
    _premise(arg, target, "modus ponens")
    f = imp.sequent.goal
    _need(isinstance(f.formula, L.Implies), "modus ponens: the first premise is not an implication")
    _need(f.pos == arg.sequent.goal.pos == target.goal.pos, "modus ponens: positions differ")
    _need(f.formula.left == arg.sequent.goal.formula, "modus ponens: the second premise is not the antecedent")
    _need(f.formula.right == target.goal.formula, "modus ponens: the consequent is not the goal")
    return _theorem(imp.origin, target, "modus ponens", (imp, arg))


# ----------------------------------------------------------------- G and F


@_rule("G elimination")
def g_elim(target: Sequent, g: Theorem) -> Theorem:
    _premise(g, target, "G elimination")
    f = g.sequent.goal
    _need(isinstance(f.formula, L.Always), "G elimination: the premise is not G φ")
    _need(f.formula.arg == target.goal.formula, "G elimination: the conclusion is not φ")
    _need(geq(target, target.goal.pos, f.pos), f"G elimination: {target.goal.pos} is not known to be at or after {f.pos}")
    return _theorem(g.origin, target, "G elimination", (g,))


def intro_positions(p: Pos, j: str) -> tuple[list[Pos], Index]:
    """The positions G introduction must cover for G φ @ p, and j's bound."""
    bound = Pos(STATE, p.index, p.offset)
    if p.seq == STATE:
        return [Pos(STATE, j, 0)], Index(j, bound)
    if p.half == 0:
        return [Pos(ENV, j, 0, 0), Pos(ENV, j, 0, 1)], Index(j, bound)
    return [Pos(ENV, j, 0, 1), Pos(ENV, j, 1, 0)], Index(j, bound)


@_rule("G introduction")
def g_intro(target: Sequent, j: str, premises: list[Theorem]) -> Theorem:
    """Γ ⊢ G φ @ p from φ at every position from p, j fresh."""
    goal = target.goal
    _need(isinstance(goal.formula, L.Always), "G introduction: the goal is not G φ")
    _fresh(target, j)
    positions, ix = intro_positions(goal.pos, j)
    _need(len(premises) == len(positions), f"G introduction needs {len(positions)} premises")
    inner = target.with_index(ix)
    for th, pos in zip(premises, positions):
        _premise(th, inner, "G introduction")
        _need(th.sequent.goal == Fact(goal.formula.arg, pos), f"G introduction: a premise does not prove φ at {pos}")
    return _theorem(premises[0].origin, target, "G introduction", premises)


@_rule("F introduction")
def f_intro(target: Sequent, th: Theorem) -> Theorem:
    _premise(th, target, "F introduction")
    goal = target.goal
    _need(isinstance(goal.formula, L.Eventually), "F introduction: the goal is not F φ")
    f = th.sequent.goal
    _need(f.formula == goal.formula.arg, "F introduction: the premise is not φ")
    _need(geq(th.sequent, f.pos, goal.pos) or geq(target, f.pos, goal.pos), f"F introduction: {f.pos} is not known to be at or after {goal.pos}")
    return _theorem(th.origin, target, "F introduction", (th,))


def f_elim_positions(p: Pos, j: str) -> tuple[list[Pos], Index]:
    """Where a hit of F P @ p can be, for a fresh j: the positions of the alternative."""
    return intro_positions(p, j)


@_rule("F elimination")
def f_elim(target: Sequent, ev: Theorem, j: str, name: str, case: Theorem) -> Theorem:
    """From Γ ⊢ F P @ p and Γ, j ≥ p, P@j ⊢ f conclude Γ ⊢ f (j fresh)."""
    _premise(ev, target, "F elimination")
    f = ev.sequent.goal
    _need(isinstance(f.formula, L.Eventually), "F elimination: the premise is not F P")
    _fresh(target, j)
    positions, ix = f_elim_positions(f.pos, j)
    facts = tuple(Fact(f.formula.arg, pos) for pos in positions)
    hit: AnyFact = facts[0] if len(facts) == 1 else OrFact(facts)
    inner = target.with_index(ix).with_hyp(name, hit)
    _premise(case, inner, "F elimination")
    _need(case.sequent.goal == target.goal, "F elimination: the case does not prove the goal")
    return _theorem(ev.origin, target, "F elimination", (ev, case))


@_rule("excluded middle")
def excluded_middle(target: Sequent, p_name: str, yes: Theorem, no_name: str, no: Theorem, prop: L.Formula, pos: Pos) -> Theorem:
    """From Γ, F P@p ⊢ f and Γ, G¬P@p ⊢ f conclude Γ ⊢ f (¬¬Q read as Q)."""
    a = target.with_hyp(p_name, Fact(L.Eventually(prop), pos))
    b = target.with_hyp(no_name, Fact(L.Always(negate(prop)), pos))
    _premise(yes, a, "excluded middle")
    _premise(no, b, "excluded middle")
    _need(yes.sequent.goal == target.goal and no.sequent.goal == target.goal, "excluded middle: a case does not prove the goal")
    return _theorem(yes.origin, target, "excluded middle (F P or G ¬P)", (yes, no))


@_rule("contradiction")
def contradiction(target: Sequent, ev: Theorem, never: Theorem) -> Theorem:
    _premise(ev, target, "contradiction")
    _premise(never, target, "contradiction")
    f, g = ev.sequent.goal, never.sequent.goal
    _need(isinstance(f.formula, L.Eventually), "contradiction: the first premise is not F P")
    _need(isinstance(g.formula, L.Always) and g.formula.arg == negate(f.formula.arg), "contradiction: the second premise is not G ¬P")
    _need(geq(target, f.pos, g.pos), f"contradiction: {f.pos} is not known to be at or after {g.pos}")
    return _theorem(ev.origin, target, "contradiction (F P and G ¬P)", (ev, never))


@_rule("ex falso")
def ex_falso(target: Sequent, th: Theorem) -> Theorem:
    _premise(th, target, "ex falso")
    _need(th.sequent.goal.formula == L.BoolConst(False), "ex falso: the premise is not false")
    return _theorem(th.origin, target, "ex falso", (th,))


@_rule("W from G")
def w_from_g(target: Sequent, th: Theorem) -> Theorem:
    _premise(th, target, "W from G")
    goal, f = target.goal, th.sequent.goal
    _need(isinstance(goal.formula, L.Unless), "W from G: the goal is not A W B")
    _need(f.formula == L.Always(goal.formula.left) and f.pos == goal.pos, "W from G: the premise is not G A at the same position")
    return _theorem(th.origin, target, "W from G", (th,))


@_rule("induction")
def induction(target: Sequent, base: Theorem, step: Theorem) -> Theorem:
    goal = target.goal
    _need(isinstance(goal.formula, L.Always), "induction: the goal is not G φ")
    phi = goal.formula.arg
    _premise(base, target, "induction")
    _premise(step, target, "induction")
    _need(base.sequent.goal == Fact(phi, goal.pos), "induction: the base is not φ at the goal's position")
    _need(step.sequent.goal == Fact(L.Always(L.Implies(phi, L.Next(phi))), goal.pos), "induction: the step is not G(φ ⇒ X φ)")
    return _theorem(base.origin, target, "induction", (base, step))


# ------------------------------------------------------------- the theory


@_rule("assumption")
def assumption(kt: KernelTheory, target: Sequent, label: str) -> Theorem:
    """A system assumption holds at state 0, a physics assumption at ε_0."""
    a = kernel_theory(kt).theory.assumption(label)
    _need(a is not None, f"the theory has no assumption {label}")
    _need(a.kind in ("system", "physics"), f"{a.tag} is a {a.kind} assumption: it is used in local steps")
    pos = Pos.zero(STATE if a.kind == "system" else ENV)
    _need(target.goal == Fact(a.formula, pos), f"{a.tag} states {a.formula}, not the goal")
    return _theorem(kt, target, f"assumption {a.tag}", labels=(a.tag,))


@_rule("suffix")
def suffix(target: Sequent, closed: Theorem) -> Theorem:
    """A closed theorem G φ holds from every state on."""
    _need(closed.closed and not closed.exists, "suffix: the premise is not a closed theorem")
    f = closed.sequent.goal
    goal = target.goal
    _need(goal.pos.seq == STATE, "suffix: the goal is not at a state position")
    if goal.pos != Pos.zero():
        _need(isinstance(f.formula, L.Always), "suffix: only G φ holds at every later state")
    _need(f.formula == goal.formula, "suffix: the theorem is not the goal")
    return _theorem(closed.origin, target, "suffix of a closed theorem", (closed,))


@_rule("at span")
def at_span(th: Theorem, span) -> Theorem:
    """The same theorem, recorded at the script span of the step that made it."""
    _need(isinstance(th, Theorem), "not a theorem")
    return Theorem(_KERNEL, th.origin, rule=th.rule, sequent=th.sequent, premises=th.premises, labels=th.labels,
                   checks=th.checks, span=span, exists=th.exists, admitted=th.admitted, note=th.note)


@_rule("sorry")
def sorry(kt: KernelTheory, target: Sequent) -> Theorem:
    return _theorem(kt, target, "sorry", admitted=True)


# ------------------------------------------------------------- local steps


@_rule("local (Z3)")
@dataclass
class LocalStep:
    """What a local step found: the theorem (None when Z3 did not answer
    unsat, or answered it only on a bounded encoding), Z3's verdict, the
    assumption labels and the hypotheses (by name) the proof used, the number
    of symbolic states, the encoding's bounds when they kept it from being a
    theorem, and, when the step's context is unsatisfiable without its goal
    (so that it proves anything), the labels and hypotheses of that conflict."""

    theorem: Optional[Theorem]
    verdict: Verdict
    labels_used: list[str]
    hyps_used: list[str]
    states: int
    bounded: list[str] = field(default_factory=list)
    conflict: Optional[tuple[list[str], list[str]]] = None  # (labels, hypotheses)
    first: int = 0  # the offset (from the goal's index) of symbolic state 0


_HYP = "hyp:"  # the tracking label of a hypothesis in a local step's query (kernel-internal)


def _split(labels) -> tuple[list[str], list[str]]:
    """Assumption labels and hypothesis names of a core of a local query."""
    return [x for x in labels if not x.startswith(_HYP)], [x[len(_HYP):] for x in labels if x.startswith(_HYP)]


def local(kt: KernelTheory, target: Sequent, labels: list[str], *, settings: SolverSettings = SolverSettings(),
          hyp_names: Optional[list[str]] = None) -> LocalStep:
    """Γ ⊢ φ@p by Z3 over one or two consecutive symbolic states.

    The goal and the hypotheses it may use are temporal-free (or X applied to
    a temporal-free formula) and indexed by the same index, at states b and
    b+1 at most.  The query asserts, for those states, only the constraints of
    the cited ``labels`` ((Action), (frame), sensor and action assertions;
    window system assumptions between b and b+1) and the hypotheses, each
    tracked; unsat proves the goal.  Returns a :class:`LocalStep`: the
    theorem or None, the labels and hypotheses Z3 needed, and its verdict."""
    encoding = kernel_theory(kt).encoding()
    theory = kt.theory
    goal = target.goal
    for lab in labels:
        _need(lab in (ACTION, FRAME, INIT) or theory.assumption(lab) is not None, f"the theory has no assumption {lab}")
    if INIT in labels:
        _need(bool(theory.init), "the theory has no init: (init) states nothing")
    _need(_local_formula(goal.formula, goal.pos), "a local step proves a formula without temporal operators (or X on one)")
    index = goal.pos.index
    usable: list[tuple[str, AnyFact]] = []
    for name, h in target.hyps:
        if hyp_names is not None and name not in hyp_names:
            continue
        facts = h.facts if isinstance(h, OrFact) else (h,)
        if all(f.pos.index == index and _local_formula(f.formula, f.pos) for f in facts):
            usable.append((name, h))
        elif hyp_names is not None:
            raise RuleError("local (Z3)", f"hypothesis {name} cannot be used in a local step at {goal.pos}")
    offsets = [_span(goal)] + [_span(f) for _, h in usable for f in (h.facts if isinstance(h, OrFact) else (h,))]
    lo = min(a for a, _ in offsets)
    hi = max(b for _, b in offsets)
    if hi - lo > 1:
        # hypotheses too far from the goal are dropped, never the goal's own states
        g_lo, g_hi = _span(goal)
        keep = []
        for name, h in usable:
            spans = [_span(f) for f in (h.facts if isinstance(h, OrFact) else (h,))]
            if all(max(g_hi, b) - min(g_lo, a) <= 1 for a, b in spans):
                keep.append((name, h))
        usable = keep
        offsets = [_span(goal)] + [_span(f) for _, h in usable for f in (h.facts if isinstance(h, OrFact) else (h,))]
        lo = min(a for a, _ in offsets)
        hi = max(b for _, b in offsets)
    _need(hi - lo <= 1, "a local step spans at most two consecutive states")
    # (init) constrains the first state: symbolic state 0 must be state 0 itself
    _need(INIT not in labels or (index is None and lo == 0), f"(init) holds at state 0 (and e(0), e'(0)), not at {goal.pos}")
    q = SolverQuery(f"local step: {goal}")
    states = list(range(hi - lo + 1))
    for s in states:
        st = encoding.state(s)
        q.background.extend(st.typing)
        if ACTION in labels:
            for c in st.action_constraints:
                q.add(ACTION, c)
        if FRAME in labels:
            q.add(FRAME, encoding.frame_constraint(s))
        for a in theory.assumptions:
            if a.tag in labels and a.kind in ("sensor", "action"):
                q.add(a.tag, encoding.assertion_constraint(a, s))

    if INIT in labels:
        for f in theory.init:
            q.add(INIT, encoding.state_formula(f, 0, {}))
    for a in theory.assumptions:
        if a.tag in labels and a.kind == "system":
            w = window_assumption(a.formula)
            if w is not None and not L.is_temporal(w[1]):
                # G Q with Q about one state: it holds in each of them
                for s in states:
                    q.add(a.tag, encoding.window(w[0], w[1], s, s, {}))
            elif len(states) == 2:
                _need(w is not None, f"{a.tag} is not a G/X system assumption; instantiate it with `by {a.tag} from ...`")
                q.add(a.tag, encoding.window(w[0], w[1], 0, 1, {}))
    for lab in labels:
        a = theory.assumption(lab)
        if a is not None and a.kind == "physics":
            raise RuleError("local (Z3)", f"{a.tag} is a physics assumption: instantiate it with `by {a.tag} from ...`")
    for name, h in usable:
        q.add(_HYP + name, _encode_fact(encoding, h, lo))
    q.goal.append(z3.Not(_encode_fact(encoding, goal, lo)))
    v = discharge(q, settings)
    used, hyps = _split(v.labels_used)
    if not v.unsat:
        return LocalStep(None, v, used, hyps, len(states), first=lo)
    bounded = encoding.restrictions
    if bounded:
        return LocalStep(None, v, used, hyps, len(states), bounded=list(bounded), first=lo)
    # a context that is unsatisfiable without the goal proves anything: say so
    alone = SolverQuery(f"{q.description} (its context alone)", labelled=list(q.labelled), background=list(q.background))
    c = discharge(alone, settings)
    conflict = _split(c.labels_used) if c.unsat else None
    # the assumptions that make the fact slots exact are used too
    used = list(dict.fromkeys(used + list(encoding.bound_labels)))
    th = _theorem(kt, target, "local (Z3)", labels=tuple(used), checks=(Check(q.description, v.labels_used, v.seconds),))
    return LocalStep(th, v, used, hyps, len(states), conflict=conflict, first=lo)


def _local_formula(f: L.Formula, pos: Pos) -> bool:
    if not L.is_temporal(f):
        return True
    if pos.seq == STATE and isinstance(f, L.Next) and not L.is_temporal(f.arg):
        return True
    return pos.seq == STATE and is_window(f)


def _span(f: Fact) -> tuple[int, int]:
    """The state offsets a fact reads."""
    off = f.pos.offset
    if f.pos.seq == STATE and L.is_temporal(f.formula):
        return off, off + 1
    return off, off


def _encode_fact(encoding, h: AnyFact, lo: int) -> z3.BoolRef:
    if isinstance(h, OrFact):
        return z3.Or(*[_encode_fact(encoding, f, lo) for f in h.facts])
    s = h.pos.offset - lo
    if h.pos.seq == ENV:
        return encoding.env_formula(h.formula, 2 * s + h.pos.half, {})
    if L.is_temporal(h.formula):
        return encoding.window((), h.formula, s, s + 1, {})
    return encoding.state_formula(h.formula, s, {})
