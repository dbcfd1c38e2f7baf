"""The one function through which Z3 can prove anything: :func:`discharge`.

A :class:`Query` holds labelled constraints (the assumptions a proof may rest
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
without it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Optional

import z3

from ..diagnostics import SoundnessError


@dataclass(frozen=True)
class SolverSettings:
    """Per-query timeout (seconds) and random seed; fixed by default so that
    verdicts repeat.  ``smt2_dir``: write each query as SMT-LIB2 there."""

    timeout: float = 60.0
    seed: int = 0
    smt2_dir: Optional[str] = None
    minimise: bool = True


@dataclass
class Query:
    description: str
    labelled: list[tuple[str, z3.BoolRef]] = field(default_factory=list)
    background: list[z3.BoolRef] = field(default_factory=list)
    goal: list[z3.BoolRef] = field(default_factory=list)

    def add(self, label: str, constraint: z3.BoolRef) -> None:
        if z3.is_true(constraint):
            return
        self.labelled.append((label, constraint))

    def labels(self) -> list[str]:
        out: list[str] = []
        for label, _ in self.labelled:
            if label not in out:
                out.append(label)
        return out


@dataclass
class Verdict:
    status: str  # "unsat" | "sat" | "unknown"
    seconds: float
    labels_used: tuple[str, ...] = ()
    model: Optional[z3.ModelRef] = None
    reason: str = ""
    smt2_path: Optional[str] = None

    @property
    def unsat(self) -> bool:
        return self.status == "unsat"


def z3_version() -> str:
    return z3.get_version_string()


def _solver(settings: SolverSettings) -> z3.Solver:
    s = z3.Solver()
    s.set("timeout", max(1, int(settings.timeout * 1000)))
    s.set("random_seed", settings.seed)
    return s


def discharge(query: Query, settings: SolverSettings = SolverSettings()) -> Verdict:
    """Decide ``background ∧ labelled ∧ goal``: unsat proves the claim whose
    negation is the goal, from the labels in the (minimised) core."""
    start = time.perf_counter()
    solver = _solver(settings)
    for c in query.background:
        solver.add(c)
    for c in query.goal:
        solver.add(c)
    literals: dict[str, z3.BoolRef] = {}
    for label, c in query.labelled:
        lit = literals.get(label)
        if lit is None:
            lit = literals[label] = z3.Bool(f"label {label}")
        solver.add(z3.Implies(lit, c))
    path = _dump(query, solver, literals, settings)
    result = solver.check(*literals.values())
    if result == z3.sat:
        return Verdict("sat", time.perf_counter() - start, model=solver.model(), smt2_path=path)
    if result == z3.unknown:
        return Verdict("unknown", time.perf_counter() - start, reason=solver.reason_unknown() or "unknown", smt2_path=path)
    if result != z3.unsat:
        raise SoundnessError(f"Z3 answered {result!r}")
    by_name = {str(lit): label for label, lit in literals.items()}
    in_core = {by_name[str(c)] for c in solver.unsat_core() if str(c) in by_name}
    # in the query's order, so that the minimised core does not depend on the
    # order Z3 happens to report it in
    core = [label for label in literals if label in in_core]
    if settings.minimise and len(core) > 1:
        core = _minimise(solver, literals, core)
    ordered = tuple(label for label in query.labels() if label in core)
    return Verdict("unsat", time.perf_counter() - start, labels_used=ordered, smt2_path=path)


def _minimise(solver: z3.Solver, literals: dict[str, z3.BoolRef], core: list[str]) -> list[str]:
    kept = list(core)
    for label in list(core):
        trial = [literals[x] for x in kept if x != label]
        if solver.check(*trial) == z3.unsat:
            kept = [x for x in kept if x != label]
    return kept


def _dump(query: Query, solver: z3.Solver, literals, settings: SolverSettings) -> Optional[str]:
    if not settings.smt2_dir:
        return None
    import os
    import re

    from ..files import create_new

    os.makedirs(settings.smt2_dir, exist_ok=True)
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", query.description)[:80] or "query"
    lines = [f"; tr-proofs query: {query.description}", f"; z3 {z3_version()}",
             "; labels: " + ", ".join(f"{label} = |{lit}|" for label, lit in literals.items())]
    text = "\n".join(lines) + "\n" + solver.to_smt2()
    if literals:
        text = text.replace("(check-sat)", "(check-sat-assuming (" + " ".join(f"|{lit}|" for lit in literals.values()) + "))")
    return create_new(settings.smt2_dir, stem, ".smt2", text)
