"""The shapes of formulas that decide which rule or query applies.

Pure predicates and rewrites on :mod:`tr_proofs.lang.formula` trees, with no
encoding behind them: the kernel, the encoder and the proof checker all ask
the same question ("is this a window?", "is this ``G P`` with P inductive?")
and get the same answer from here.

* a *window* formula has no temporal operator but X directly on state
  formulas: it reads one state and the next;
* a *window assumption* is ``∀x̄. G φ`` with φ a window formula (the system
  assumptions the k-induction step may use);
* an *inductive* property is ``G P`` with P a state or window formula.

>>> from tr_proofs.lang import formula as L
>>> p = L.Prop("bot_in_front")
>>> is_window(L.Next(p)), is_window(L.Next(L.Next(p)))
(True, False)
>>> inductive_body(L.Always(p)) == p, inductive_body(L.Eventually(p))
(True, None)
>>> negate(L.Not(p)) == p
True
"""

from __future__ import annotations

from typing import Optional

from ..lang import formula as L


def strip_foralls(f: L.Formula) -> tuple[tuple[L.QVar, ...], L.Formula]:
    vs: list[L.QVar] = []
    while isinstance(f, L.Forall):
        vs.extend(f.vars)
        f = f.body
    return tuple(vs), f


def is_window(f: L.Formula) -> bool:
    """A formula whose only temporal operators are X directly on state formulas."""
    if isinstance(f, L.Next):
        return not L.is_temporal(f.arg)
    if isinstance(f, (L.Always, L.Eventually, L.Until, L.Unless)):
        return False
    return all(is_window(c) for c in L.children(f))


def window_assumption(f: L.Formula) -> Optional[tuple[tuple[L.QVar, ...], L.Formula]]:
    """``∀x̄. G φ`` with φ a window formula: (x̄, φ); otherwise None.  These are the
    G/X-only system assumptions that the k-induction step may use."""
    vs, body = strip_foralls(f)
    if isinstance(body, L.Always) and is_window(body.arg):
        return vs, body.arg
    return None


def inductive_body(prop: L.Formula) -> Optional[L.Formula]:
    """P when the property is G P with P a state or window formula (k-induction
    applies), else None."""
    if isinstance(prop, L.Always) and (not L.is_temporal(prop.arg) or is_window(prop.arg)):
        return prop.arg
    return None


def negate(f: L.Formula) -> L.Formula:
    """¬f, with a double negation removed (¬¬Q is Q)."""
    return f.arg if isinstance(f, L.Not) else L.Not(f)
