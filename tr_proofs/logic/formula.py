"""Formulas of the paper's logic: state formulas and LTL over TeleoR traces.

State formulas talk about one TeleoR state (ε, β, ε′):

* ``bel Q``: the QuLog condition Q has a solution in β (formula variables are
  substituted first, the rest of Q's variables are existential);
* ``do A``: A is one of β's ``do`` facts (closed world);
* ``active(C, N)``: C is executing and rule N is its active rule;
* comparisons of environment expressions, ``rot_spd = 0.5``, ``rot_spd' = K``
  (unprimed read in ε, primed in ε′), and bare boolean env variables;

combined with the connectives, rigid quantifiers ``forall``/``exists`` and the
temporal operators X G F U W.  ``E |- P`` (:class:`Entails`) is the paper's
assertion form, used by sensor and action assumptions and meaning G(E ⇒ P) at
every state.

Formula nodes are frozen dataclasses with source spans (not compared), like the
program AST in :mod:`tr_proofs.lang.ast`; terms inside formulas are that
module's terms, with :class:`EnvRef` for environment variables.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, Optional

from ..diagnostics import Span
from ..lang.ast import Condition, Term, TypeExpr


def _span() -> Optional[Span]:
    return field(default=None, compare=False, repr=False, kw_only=True)


@dataclass(frozen=True)
class EnvRef(Term):
    """An environment variable; ``primed`` reads it in ε′ (in a physics
    assumption there is only one environment per position and no primes)."""

    name: str
    primed: bool = False


@dataclass(frozen=True)
class Formula:
    span: Optional[Span] = _span()


@dataclass(frozen=True)
class BoolConst(Formula):
    value: bool


@dataclass(frozen=True)
class Prop(Formula):
    """A bare name in formula position; resolved to a boolean env variable."""

    name: str
    primed: bool = False


@dataclass(frozen=True)
class Compare(Formula):
    """``L op R`` over environment expressions, numbers, atoms and formula
    variables; op one of ``= \\= < > =< >=`` (``!=`` and ``≠`` read as ``\\=``)."""

    op: str
    left: Term
    right: Term


@dataclass(frozen=True)
class Bel(Formula):
    query: Condition


@dataclass(frozen=True)
class Do(Formula):
    action: Term


@dataclass(frozen=True)
class Active(Formula):
    call: Term
    rule: int


@dataclass(frozen=True)
class Raises(Formula):
    """The run-time evaluation of ``call``'s rules may stop with an error (a
    ``fun`` with no rule for its arguments, a division by zero).  Internal:
    there is no syntax for it; completeness needs ``G ¬raises(C)``."""

    call: Term


@dataclass(frozen=True)
class Not(Formula):
    arg: Formula


@dataclass(frozen=True)
class And(Formula):
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Or(Formula):
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Implies(Formula):
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Iff(Formula):
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Entails(Formula):
    """``E |- P``: at every state, E implies P (sensor and action assertions)."""

    left: Formula
    right: Formula


@dataclass(frozen=True)
class QVar:
    """A quantified variable; ``type`` None until inferred."""

    name: str
    type: Optional[TypeExpr] = None
    span: Optional[Span] = _span()


@dataclass(frozen=True)
class Forall(Formula):
    vars: tuple[QVar, ...]
    body: Formula


@dataclass(frozen=True)
class Exists(Formula):
    vars: tuple[QVar, ...]
    body: Formula


@dataclass(frozen=True)
class Next(Formula):
    arg: Formula


@dataclass(frozen=True)
class Always(Formula):
    arg: Formula


@dataclass(frozen=True)
class Eventually(Formula):
    arg: Formula


@dataclass(frozen=True)
class Until(Formula):
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Unless(Formula):
    """Weak until, the paper's W: ``A W B`` is ``(A U B) | G A``."""

    left: Formula
    right: Formula


UNARY_TEMPORAL = (Next, Always, Eventually)
BINARY_TEMPORAL = (Until, Unless)
BINARY = (And, Or, Implies, Iff, Entails, Until, Unless)
QUANTIFIERS = (Forall, Exists)


def children(f: Formula) -> tuple[Formula, ...]:
    if isinstance(f, (Not, Next, Always, Eventually)):
        return (f.arg,)
    if isinstance(f, BINARY):
        return (f.left, f.right)
    if isinstance(f, QUANTIFIERS):
        return (f.body,)
    return ()


def subformulas(f: Formula) -> Iterator[Formula]:
    yield f
    for c in children(f):
        yield from subformulas(c)


def is_temporal(f: Formula) -> bool:
    return any(isinstance(g, UNARY_TEMPORAL + BINARY_TEMPORAL) for g in subformulas(f))


def conj(items: list[Formula]) -> Formula:
    if not items:
        return BoolConst(True)
    out = items[0]
    for item in items[1:]:
        out = And(out, item)
    return out


def disj(items: list[Formula]) -> Formula:
    if not items:
        return BoolConst(False)
    out = items[0]
    for item in items[1:]:
        out = Or(out, item)
    return out


def abbreviate(f: Formula, definitions: dict[str, Formula]) -> Formula:
    """``f`` with every subformula that is a definition's body folded back into
    the definition's name (proof scripts' ``define NAME = ...``), for display."""
    from dataclasses import fields, replace

    for name, body in definitions.items():
        if f == body:
            return Prop(name)
    changes = {}
    for fl in fields(f):
        v = getattr(f, fl.name)
        if isinstance(v, Formula):
            changes[fl.name] = abbreviate(v, definitions)
    return replace(f, **changes) if changes else f
