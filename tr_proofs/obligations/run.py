"""Running all the obligations of a theory, in parallel, in a fixed order.

Obligations are independent, so they are discharged over a process pool
(``jobs`` workers, forked with the theory and its encoding where that is
safe, else each loading the theory once); results come back as plain
data and are reported in generation order whatever order they finish in.
When the vacuity obligation is refuted (the assumptions are inconsistent), no
other obligation is reported proved: every other one is "not attempted" (a
ground action is still mode-checked), whether or not it was discharged before
the refutation came back, so the report does not depend on ``jobs``; neither do
counterexamples, which the strategies make canonical.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Callable, Optional

import z3

from ..diagnostics import InternalError, UnsupportedError
from ..solver import SolverSettings, z3_version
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
    reaches: Optional[dict] = None  # a proved regression: the earlier rules it reaches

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
            "reaches": self.reaches,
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
        percepts = percepts_file_text(cex.trace, header=_percepts_header(ob, outcome, theory, task, cex))
    return Result(ob.id, ob.kind, ob.call, ob.rule, outcome.status, outcome.method, outcome.seconds, outcome.vacuous,
                  list(outcome.labels), cex_json, percepts, list(outcome.notes), outcome.warning,
                  reaches=outcome.reaches)


def _percepts_header(ob: Obligation, outcome, theory: Theory, task: A.Term, cex) -> str:
    """The comment lines of a saved counterexample: what it refutes, and the
    environment of each step, which a percept file cannot carry otherwise."""
    lines = [f"counterexample to {ob.id} ({outcome.method})", f"from {theory.path}, task {print_term(task)}"]
    for i, st in enumerate(cex.trace.states, start=1):
        before = ", ".join(f"{k} = {print_term(v)}" for k, v in st.env.items())
        after = ", ".join(f"{k} = {print_term(v)}" for k, v in st.post.items())
        if before or after:
            lines.append(f"step {i}: env {before or '-'}; after the step {after or '-'}")
    return "\n".join(lines)


# ------------------------------------------------------------- the workers

_WORKER: dict = {}  # per worker process: its own theory and workspace (set by the initializer)


class _Pool(ProcessPoolExecutor):
    """A process pool that, left by an exception (above all an interrupt:
    SIGINT, SIGTERM), ends its workers at once instead of waiting for the
    obligations they are discharging; none is left behind."""

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            return super().__exit__(exc_type, exc, tb)
        workers = list((getattr(self, "_processes", None) or {}).values())
        self.shutdown(wait=False, cancel_futures=True)
        for w in workers:
            if w.is_alive():
                w.terminate()
        for w in workers:
            w.join(0.5)
            if w.is_alive():
                w.kill()
                w.join(0.5)
        return False


def _init_worker(path: str, task_text: str, bound: int, settings: SolverSettings, progress: bool) -> None:
    from .discharge import Workspace

    # Ctrl-C at a terminal reaches the whole process group: the parent stops
    # the workers (SIGTERM), so they must not die of it on their own with a traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    z3.set_param("ctrl_c", False)
    theory = load_theory(path)
    task = _task(theory, task_text)
    found = survey(theory, task)
    _WORKER["theory"] = theory
    _WORKER["task"] = task
    _WORKER["obligations"] = {ob.id: ob for ob in obligations(theory, task, progress=progress, found=found)}
    _WORKER["ws"] = Workspace(theory, task, bound=bound, settings=settings, problems=_problem_messages(found))


def _init_forked(progress: bool) -> None:
    """A forked worker's initializer: the parent's theory, obligations and
    workspace are already in this process (:data:`_FORK`), nothing is loaded
    again."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # the parent's handlers and wakeup pipe (tr-prove's SignalGuard) are not
    # this process's: a SIGTERM from the pool ends this worker alone
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.set_wakeup_fd(-1)
    z3.set_param("ctrl_c", False)
    theory, task, obs, ws = _FORK["shared"]
    _WORKER.update(theory=theory, task=task, obligations={ob.id: ob for ob in obs}, ws=ws)


#: the name of tr-prove's signal-watcher thread (cli.SignalGuard), the one
#: thread besides this one that a fork may leave behind
SIGNAL_WATCHER = "tr-prove-signals"

_FORK: dict = {}  # the parent's, read by forked workers only (set just before the pool forks them)


def _pool_context(theory: Theory, task: A.Term, obs: list[Obligation], ws, bound: int, settings: SolverSettings,
                  progress: bool):
    """The start method of the pool's workers and their initializer.  Fork
    where it is safe (a POSIX system, no thread running but this one and
    tr-prove's signal watcher, which waits in a read and holds no lock: a
    fork copies only the calling thread, so another one could hold a lock,
    Z3's or Python's, that the copy never releases): a forked worker starts
    with the parent's theory, obligations and encoding, in a few
    milliseconds instead of a new interpreter loading them all again.
    Otherwise (an editor's server with its threads, Windows) spawn."""
    import multiprocessing
    import threading

    others = [t for t in threading.enumerate() if t is not threading.current_thread()]
    if "fork" in multiprocessing.get_all_start_methods() and all(t.name == SIGNAL_WATCHER for t in others):
        try:
            ws.encoding()  # built once here, inherited by every worker
        except UnsupportedError:  # the construct it cannot encode is each obligation's to report
            pass
        # what each worker would import for the report of its first refuted
        # obligation (report/trace.py replays it): imported once, here
        from ..runtime import percepts, simulate  # noqa: F401

        _FORK["shared"] = (theory, task, obs, ws)
        # a worker flushes its copy of the standard streams when it ends:
        # nothing written before the fork may be left in them to come out twice
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (AttributeError, OSError, ValueError):
                pass
        return multiprocessing.get_context("fork"), _init_forked, (progress,)
    return multiprocessing.get_context("spawn"), _init_worker, (theory.path, print_term(task), bound, settings, progress)


def _work(ob_ids: tuple[str, ...]) -> list[Result]:
    from .discharge import discharge_obligation

    out = []
    for ob_id in ob_ids:
        ob = _WORKER["obligations"][ob_id]
        out.append(_result(ob, discharge_obligation(ob, _WORKER["ws"]), _WORKER["theory"], _WORKER["task"]))
    return out


def work_units(obs: list[Obligation]) -> list[list[int]]:
    """The obligations (their indexes) a worker discharges together: each
    alone, but a rule's regression with its live_rule obligation (after it),
    since both ask whether the rule is dead and the workspace keeps the
    answer (:meth:`~tr_proofs.obligations.discharge.Workspace.never_active`)."""
    units: list[list[int]] = []
    live: dict = {}
    for n, ob in enumerate(obs):
        unit = live.get((ob.call, ob.rule)) if ob.kind == "regression" else None
        if unit is not None:
            unit.append(n)
            continue
        units.append([n])
        if ob.kind == "live_rule":
            live[(ob.call, ob.rule)] = units[-1]
    return units


#: the relative cost of a work unit by the kinds of its obligations, the
#: longest first (the tower builder's: a live rule and its regression about
#: ten times a completeness, which is ten times a ground action's mode
#: check); the vacuity obligation first of all, since its refutation ends the run
_COST = {"vacuity": 100, "regression": 10, "progress": 10, "goal": 10, "invariant": 10, "live_rule": 5,
         "completeness": 1, "ground_action": 0}

#: mode checks (milliseconds each) sent to a worker together, not one by one
STATIC_BATCH = 32


def submission_order(obs: list[Obligation], units: list[list[int]]) -> list[list[int]]:
    """The work units in the order the pool is given them: the costliest
    first (:data:`_COST`), so that the last ones, which a worker may end on
    alone while the other waits, are short; the ground actions' mode checks
    in batches of :data:`STATIC_BATCH`, one message each.  Results are
    reported in generation order whatever this order is."""
    cost = lambda unit: sum(_COST.get(obs[n].kind, 10) for n in unit)  # noqa: E731
    ordered = sorted(units, key=lambda unit: -cost(unit))  # stable: generation order among equals
    out: list[list[int]] = []
    static: list[int] = []
    for unit in ordered:
        if cost(unit) == 0:
            static.extend(unit)
            if len(static) == STATIC_BATCH:
                out.append(static)
                static = []
        else:
            out.append(unit)
    if static:
        out.append(static)
    return out


def _task(theory: Theory, task_text: str) -> A.Term:
    from ..syntax.parser import parse_term

    return parse_term(task_text, "--task")


def run_obligations(theory: Theory, task: A.Term, *, bound: int = 20,
                    settings: SolverSettings = SolverSettings(), jobs: int = 1, progress: bool = False,
                    on_result: Optional[Callable[[int, int, Result], None]] = None,
                    kinds: Optional[set[str]] = None) -> Run:
    """Discharge every obligation of ``task`` (those of ``kinds`` only, if given),
    over ``jobs`` worker processes, and report them in generation order."""
    from .discharge import Workspace, discharge_obligation

    start = time.perf_counter()
    found = survey(theory, task)
    problems = _problem_messages(found)
    obs = obligations(theory, task, progress=progress, found=found)
    if kinds:
        obs = [ob for ob in obs if ob.kind in kinds]
    results: list[Optional[Result]] = [None] * len(obs)
    done = 0
    ws = Workspace(theory, task, bound=bound, settings=settings, problems=problems)
    if jobs > 1 and len(obs) > 1:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        ctx, init, initargs = _pool_context(theory, task, obs, ws, bound, settings, progress)
        try:
            with _Pool(max_workers=min(jobs, len(obs)), mp_context=ctx, initializer=init, initargs=initargs) as pool:
                futures = {pool.submit(_work, tuple(obs[n].id for n in unit)): unit
                           for unit in submission_order(obs, work_units(obs))}
                for fut in as_completed(futures):
                    if fut.cancelled():
                        continue
                    for n, result in zip(futures[fut], fut.result()):
                        results[n] = result
                        done += 1
                        if on_result:
                            on_result(done, len(obs), result)
                        if result.kind == "vacuity" and result.status == "refuted":
                            # nothing else can be proved: do not wait for it
                            for other in futures:
                                other.cancel()
        except BrokenProcessPool as exc:
            raise InternalError(f"a worker process of the pool failed ({exc}); run with --jobs 1 to see why") from None
        finally:
            _FORK.clear()
    else:
        for n, ob in enumerate(obs):
            results[n] = _result(ob, discharge_obligation(ob, ws), theory, task)
            done += 1
            if on_result:
                on_result(done, len(obs), results[n])
            if ob.kind == "vacuity" and results[n].status == "refuted":
                break
    final = _inconsistency(obs, results, ws, theory, task)
    return Run(theory.path, print_term(task), bound, final, time.perf_counter() - start, problems)


def _problem_messages(found) -> list[str]:
    return list(dict.fromkeys(p.message for p in found.problems))


def _inconsistency(obs: list[Obligation], results: list[Optional[Result]], ws, theory: Theory, task: A.Term) -> list[Result]:
    """With inconsistent assumptions everything follows, so nothing else is
    proved: every other obligation is reported unknown, "not attempted" (the
    same whether or not it was discharged before the inconsistency was found,
    so the report does not depend on --jobs).  A ground action is static: its
    mode check is still run, and a violation is still refuted."""
    from .discharge import discharge_obligation

    vac = next((r for r in results if r is not None and r.kind == "vacuity"), None)
    if vac is None or vac.status != "refuted":
        missing = [ob.id for ob, r in zip(obs, results) if r is None]
        if missing:
            raise InternalError(f"obligations without a result: {', '.join(missing)}")
        return [r for r in results if r is not None]
    why = f"the assumptions {', '.join(vac.assumptions_used)} are inconsistent, so nothing is reported proved"
    out: list[Result] = []
    for ob, r in zip(obs, results):
        if ob.kind == "vacuity":
            out.append(r)
        elif ob.kind == "ground_action":
            r = r or _result(ob, discharge_obligation(ob, ws), theory, task)
            if r.status == "proved":
                r = Result(ob.id, ob.kind, ob.call, ob.rule, "unknown", r.method, r.seconds,
                           notes=[why, "the mode check alone finds every action of the rule ground"])
            out.append(r)
        else:
            out.append(Result(ob.id, ob.kind, ob.call, ob.rule, "unknown", "not attempted", 0.0,
                              notes=[why]))
    return out


def default_jobs() -> int:
    """The number of cores this process may run on: the default ``--jobs``
    and the cap on it (more workers than cores only compete for them)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)
