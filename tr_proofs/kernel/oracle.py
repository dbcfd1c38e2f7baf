"""The one function through which Z3 can prove anything: :func:`discharge`.

A :class:`SolverQuery` holds labelled constraints (the assumptions a proof may rest
on, one label each: ``(1)``, ``(frame)``, ``(Action)``, ...), background
constraints (typing and definitions of auxiliary variables, which restrict
nothing) and the goal constraints (the negation of what is claimed).

    unsat    a :class:`Verdict` with status "unsat" and the labels of a
             minimised unsat core: the claim follows from those labels;
    sat      status "sat" and the model: a countermodel to decode;
    unknown  status "unknown" with Z3's reason (timeout, incomplete
             quantifier reasoning, ...): never a pass.

Labels are tracked with assumption literals, so one solver call answers the
query and gives the core; the core is then minimised by deletion (each label
is dropped in turn and kept only if the query becomes satisfiable or unknown
without it).  The Z3 plumbing (settings, tracking, cores, SMT-LIB dumps) is
:mod:`tr_proofs.solver`, shared with the untrusted search; what makes an
unsat answer a proof is that a kernel rule built the query.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator, Optional

from ..solver import SharedBackgrounds, SolverQuery, SolverSettings, Verdict, decide, z3_version

__all__ = ["SolverQuery", "SolverSettings", "Verdict", "discharge", "kept_solvers", "z3_version"]

#: solvers kept with the background and labelled constraints of the recent
#: queries of one question (a cache: it saves asserting and internalising the
#: same symbolic state for every kernel query about it, and decides nothing);
#: None outside :func:`kept_solvers`, where every query has a fresh solver
_SHARED: Optional[SharedBackgrounds] = None


@contextmanager
def kept_solvers() -> Iterator[None]:
    """Keep solvers for the kernel queries made inside (one obligation, one
    property, one theorem of a script).

    A kept solver decides each query on exactly its constraints, but which
    labels its unsat core names can depend on the goals it decided before.
    Keeping them for one question only makes those labels a function of the
    question: the same whatever ran before it in the process, whichever
    worker of the pool it went to, and whether the proof cache answered an
    earlier one.  A scope opened inside another is the same scope."""
    global _SHARED
    if _SHARED is not None:
        yield
        return
    _SHARED = SharedBackgrounds()
    try:
        yield
    finally:
        _SHARED = None


def discharge(query: SolverQuery, settings: SolverSettings = SolverSettings()) -> Verdict:
    """Decide ``background ∧ labelled ∧ goal``: unsat proves the claim whose
    negation is the goal, from the labels in the (minimised) core.  A query
    whose background and labelled constraints are an earlier query's is
    decided in that query's solver, the goal in a scope of its own
    (:class:`~tr_proofs.solver.SharedBackgrounds`), when both are made inside
    one :func:`kept_solvers`."""
    return decide(query, settings, _SHARED)
