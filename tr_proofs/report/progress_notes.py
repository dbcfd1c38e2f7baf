"""What a failed attempt of kernel rule *physics progress* means, in the theory's terms.

The kernel records why the rule failed in its own notation (the sub-check
``(a)`` … ``(d)`` of its docstring, ε and ε′); that record stays as it is.
This module turns it into the sentence ``verify`` shows a user: which
physics assumption was tried, for which state formula R, which formula did
not follow, and where (after the step, before the next, at one state).
"""

from __future__ import annotations

from ..kernel.rules import progress_shape
from ..lang import formula as L
from ..lang.printer import print_formula


def _show(f: L.Formula) -> str:
    return print_formula(f)


def _subcheck(failure) -> str:
    """The letter of the kernel's sub-check that failed ("a" … "d"), or ""."""
    if failure.checks:
        d = failure.checks[-1].description
        if len(d) > 3 and d[0] == "(" and d[2] == ")" and d[1] in "abcd":
            return d[1]
    return ""


def _undecided(failure) -> str:
    """Why the failed check is not a countermodel ("" when it is one)."""
    v = failure.verdict
    if v is None or v.status == "sat":
        return ""
    if v.status == "unknown":
        return f"Z3 could not decide it ({v.reason})"
    return f"Z3 answered {v.status}"


def physics_attempt_note(assumption, r: L.Formula, failure) -> str:
    """One sentence for a :class:`~tr_proofs.kernel.rules.Failure` of physics
    progress through ``assumption`` (of the shape G((A W B) ⇒ F B) or
    G(A ⇒ F B)) for the state formula ``r``."""
    cond, goal, _ = progress_shape(assumption.formula)
    head = f"tried physics assumption {assumption.tag} {_show(assumption.formula)} for R = {_show(r)}"
    if failure.bounded:
        return (f"{head}: every step of the argument holds, but only on the bounded encoding, "
                f"so it proves nothing ({failure.reason})")
    a, b, rs = _show(cond), _show(goal), _show(r)
    letter = _subcheck(failure)
    undecided = _undecided(failure)
    if letter == "a":
        claim = f"R holding at a step should make {a} hold after that step"
        found = (f"it does not: Z3 found a state where {rs} holds and, after the step, {a} is false "
                 "(the rule's actions need not make it hold)")
    elif letter == "b":
        claim = f"{a} should carry over from after one step to before the next while R stays true"
        found = (f"it does not: Z3 found two consecutive states, R true in both, where {a} holds after the first "
                 "step and is false before the second (nothing keeps it between steps)")
    elif letter in ("c", "d"):
        where = "before the step" if letter == "c" else "after the step"
        claim = f"{b} {where} should make R false at that step"
        found = f"it does not: Z3 found a state where {b} holds {where} and {rs} still holds"
    else:
        return f"{head}: {failure.reason}"
    return f"{head}: {claim}; " + (f"{undecided}" if undecided else found)


def stronger_antecedent_note(assumption, r: L.Formula, antecedent: L.Formula, proved: L.Formula, failure) -> str:
    """One sentence for a failed *stronger antecedent* after physics progress
    through ``assumption`` proved ``proved`` = G(R ⇒ F ¬R)."""
    head = f"tried physics assumption {assumption.tag} {_show(assumption.formula)}: it proves {_show(proved)}"
    if failure.bounded:
        return f"{head}, and {_show(antecedent)} implies {_show(r)} only on the bounded encoding ({failure.reason})"
    undecided = _undecided(failure)
    tail = undecided if undecided else f"Z3 found a state where {_show(antecedent)} holds and {_show(r)} is false"
    return f"{head}, but {_show(antecedent)} does not imply {_show(r)} in every state, so the property does not follow: {tail}"
