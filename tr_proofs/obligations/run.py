"""Running all the obligations of a theory, in parallel, in a fixed order.

Obligations are independent, so they are discharged over a process pool
(``jobs`` workers, each loading the theory once); results come back as plain
data and are reported in generation order whatever order they finish in.
When the vacuity obligation is refuted (the assumptions are inconsistent), no
other obligation is reported proved.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Callable, Optional

from ..kernel.discharge import SolverSettings, z3_version
from ..lang import ast as A
from ..lang.printer import print_term
from ..logic.theory import Theory, load_theory
from .generate import Obligation, obligations, survey


@dataclass
class Result:
    """One obligation's verdict as plain data (what the JSON reports)."""

    id: str
    kind: str
    call: Optional[str]
    rule: Optional[int]
    status: str
    method: str
    seconds: float
    vacuous: bool = False
    assumptions_used: list[str] = field(default_factory=list)
    counterexample: Optional[dict] = None
    percepts_text: Optional[str] = None
    notes: list[str] = field(default_factory=list)
    warning: Optional[str] = None
    proof_script: Optional[str] = None

    def to_json(self) -> dict:
        return {
            "id": self.id,
            "kind": self.kind,
            "call": self.call,
            "rule": self.rule,
            "status": self.status,
            "method": self.method,
            "vacuous": self.vacuous,
            "assumptions_used": self.assumptions_used,
            "seconds": round(self.seconds, 3),
            "counterexample": self.counterexample,
            "notes": self.notes,
            "warning": self.warning,
            "proof_script": self.proof_script,
        }


@dataclass
class Run:
    theory: str
    task: str
    bound: int
    results: list[Result]
    seconds: float
    problems: list[str] = field(default_factory=list)
    z3_version: str = field(default_factory=z3_version)

    def counts(self) -> dict[str, int]:
        out = {"proved": 0, "refuted": 0, "unknown": 0}
        for r in self.results:
            out[r.status] += 1
        return out

    @property
    def all_proved(self) -> bool:
        """Exit 0: everything proved, dead rules (refuted live_rule) being warnings."""
        return all(r.status == "proved" or (r.kind == "live_rule" and r.status == "refuted") for r in self.results)


def _result(ob: Obligation, outcome, theory: Theory, task: A.Term) -> Result:
    from ..report.trace import counterexample_json, percepts_file_text

    cex = outcome.counterexample
    cex_json = percepts = None
    if cex is not None and outcome.status == "refuted":
        cex_json = counterexample_json(theory, task, cex.trace, cex.rigid)
        percepts = percepts_file_text(cex.trace, header=f"counterexample to {ob.id}\nfrom {theory.path}, task {print_term(task)}")
    return Result(ob.id, ob.kind, ob.call, ob.rule, outcome.status, outcome.method, outcome.seconds, outcome.vacuous,
                  list(outcome.labels), cex_json, percepts, list(outcome.notes), outcome.warning)


# ------------------------------------------------------------- the workers

_WORKER: dict = {}  # per worker process: its own theory and workspace (set by the initializer)


def _init_worker(path: str, task_text: str, bound: int, settings: SolverSettings, progress: bool) -> None:
    from .discharge import Workspace

    theory = load_theory(path)
    task = _task(theory, task_text)
    _WORKER["theory"] = theory
    _WORKER["task"] = task
    _WORKER["obligations"] = {ob.id: ob for ob in obligations(theory, task, progress=progress)}
    _WORKER["ws"] = Workspace(theory, task, bound=bound, settings=settings)


def _work(ob_id: str) -> Result:
    from .discharge import discharge_obligation

    ob = _WORKER["obligations"][ob_id]
    outcome = discharge_obligation(ob, _WORKER["ws"])
    return _result(ob, outcome, _WORKER["theory"], _WORKER["task"])


def _task(theory: Theory, task_text: str) -> A.Term:
    from ..syntax.parser import parse_term

    return parse_term(task_text, "--task")


def run_obligations(theory: Theory, task: A.Term, *, bound: int = 20,
                    settings: SolverSettings = SolverSettings(), jobs: int = 1, progress: bool = False,
                    on_result: Optional[Callable[[int, int, Result], None]] = None,
                    kinds: Optional[set[str]] = None) -> Run:
    from .discharge import Workspace, discharge_obligation

    start = time.perf_counter()
    found = survey(theory, task)
    obs = obligations(theory, task, progress=progress, found=found)
    if kinds:
        obs = [ob for ob in obs if ob.kind in kinds]
    results: list[Optional[Result]] = [None] * len(obs)
    done = 0
    if jobs > 1 and len(obs) > 1:
        import multiprocessing

        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init_worker,
                                 initargs=(theory.path, print_term(task), bound, settings, progress)) as pool:
            futures = {pool.submit(_work, ob.id): n for n, ob in enumerate(obs)}
            from concurrent.futures import as_completed

            for fut in as_completed(futures):
                n = futures[fut]
                results[n] = fut.result()
                done += 1
                if on_result:
                    on_result(done, len(obs), results[n])
    else:
        ws = Workspace(theory, task, bound=bound, settings=settings)
        for n, ob in enumerate(obs):
            results[n] = _result(ob, discharge_obligation(ob, ws), theory, task)
            done += 1
            if on_result:
                on_result(done, len(obs), results[n])
    final = [r for r in results if r is not None]
    _inconsistency(final)
    problems = [p.message for p in found.problems]
    return Run(theory.path, print_term(task), bound, final, time.perf_counter() - start, problems)


def _inconsistency(results: list[Result]) -> None:
    """With inconsistent assumptions everything follows: nothing else is proved."""
    vac = next((r for r in results if r.kind == "vacuity"), None)
    if vac is None or vac.status != "refuted":
        return
    why = "the assumptions are inconsistent (" + ", ".join(vac.assumptions_used) + "), so nothing proved from them means anything"
    for r in results:
        if r is not vac and r.status == "proved" and r.kind != "ground_action":
            r.status = "unknown"
            r.notes.insert(0, why)


def default_jobs() -> int:
    return max(1, os.cpu_count() or 1)
