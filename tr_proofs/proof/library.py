"""Proof scripts as a library for ``tr-prove obligations --proofs DIR``.

Every ``.trp`` script in DIR is checked; a theorem it proves (no failed step,
no ``sorry``) about the same theory and task — the same kernel context, which
fingerprints every source file and the task — whose statement is an
obligation's formula makes that obligation proved, naming the script.
Scripts about other theories are skipped; a script that does not check
proves nothing.
"""

from __future__ import annotations

import os

from ..diagnostics import InputError, InternalError, UnsupportedError
from ..lang import ast as A
from ..lang.printer import print_term
from ..logic.theory import Theory, load_theory


def proved_statements(theory: Theory, task: A.Term, directory: str, settings) -> tuple[list[tuple[object, str, object]], list[str]]:
    """(formula, script path, theorem) for every theorem proved about this
    theory and task in ``directory``, and notes on the scripts skipped."""
    from ..kernel.theory import KernelTheory
    from .checker import check_script
    from .script import parse_script_file

    if not os.path.isdir(directory):
        raise InputError.at(None, f"--proofs {directory}: not a directory")
    want = KernelTheory.load(theory, task).context
    found: list[tuple[object, str, object]] = []
    notes: list[str] = []
    for name in sorted(os.listdir(directory)):
        if not name.endswith(".trp"):
            continue
        path = os.path.join(directory, name)
        try:
            # a script about another theory file proves nothing here: not checked at all
            # (its theorems would fail the context test below anyway), which keeps a slow one off other theories' runs
            script = parse_script_file(path)
            if os.path.realpath(script.theory_file) != os.path.realpath(theory.path):
                task_of = script.task if script.task is not None else load_theory(script.theory_file).task
                notes.append(f"{path}: about {script.theory_file} (task {print_term(task_of) if task_of is not None else 'none'}), "
                             "not this theory")
                continue
            result = check_script(path, settings)
        except InputError as exc:
            notes.append(f"{path}: does not parse ({exc.diagnostics[0].message})")
            continue
        for t in result.theorems:
            th = t.theorem
            if t.status != "proved" or th is None or th.admitted or not th.closed:
                continue
            if th.context != want:
                notes.append(f"{path}: about {result.theory_path} (task {result.task}), not this theory")
                break
            found.append((th.formula, path, th))
    return found, notes


def _may_raise(theory: Theory, task: A.Term, call: str) -> bool:
    from ..encode.state import TheoryEncoding

    try:
        return bool(TheoryEncoding(theory, task).may_raise(call))
    except UnsupportedError:
        return True


def apply_proofs(run, theory: Theory, task: A.Term, directory: str, settings) -> list[str]:
    """Mark the obligations of ``run`` that a checked script proves; returns
    notes on the scripts that were skipped (other theories, parse errors)."""
    from ..obligations.generate import obligations

    found, notes = proved_statements(theory, task, directory, settings)
    formulas = {ob.id: ob.formula for ob in obligations(theory, task, progress=any(r.kind == "progress" for r in run.results))}
    inconsistent = any(r.kind == "vacuity" and r.status == "refuted" for r in run.results)
    for r in run.results:
        f = formulas.get(r.id)
        if f is None:
            continue
        for formula, path, th in found:
            if formula != f:
                continue
            if r.kind == "completeness" and r.status != "proved" and _may_raise(theory, task, r.call):
                # the guards formula reads a guard that stops the run as false:
                # completeness also needs G ¬raises(C), which no script states
                r.notes.append(f"{path} proves the guards formula, but evaluating the guards of {r.call} may stop "
                               "with a run-time error, so that does not make it complete")
                break
            if r.status == "refuted":
                # a checked proof of something a confirmed lasso refutes: a bug
                raise InternalError(f"{path} proves {r.id}, which a confirmed counterexample refutes")
            if inconsistent:
                r.notes.append(f"{path} proves it, but the assumptions are inconsistent")
                break
            also = " (also found automatically)" if r.status == "proved" else ""
            r.status = "proved"
            r.method = f"proof script {path}{also}"
            r.proof_script = path
            r.assumptions_used = list(th.labels)
            r.counterexample = None
            r.percepts_text = None
            r.notes = []
            break
    return notes
