"""Checking a proof script through the proof cache: theorem records and the
vacuity verdict taken from the cache where their keys are stored (the key is
described in :mod:`tr_proofs.cache`)."""

from __future__ import annotations

import re
import time
from typing import Iterable, Optional

from ..diagnostics import Diagnostic, InputError, Span
from ..lang.printer import print_term
from ..logic.theory import load_modules, load_theory
from ..strategies import Outcome, theory_vacuity
from ..proof.checker import CheckResult, Checker, Imports, StepRecord, TheoremRecord
from ..proof.script import TheoremSpec, parse_script_file, parse_script_text
from . import ProofCache, file_state, fingerprint, settings_part

# ------------------------------------------------------------ per theorem

_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")

_STEP_FIELDS = ("before", "after", "column", "kind", "status", "depth", "text", "fact_text", "rule", "cited", "labels_used", "hyps_used",
                "name", "goal_before", "goal_after", "seconds", "message", "counterexample", "warning", "hint")


class Cancelled(Exception):
    """The check was cancelled (the editor's document changed again)."""


class CachedVerdict:
    """What a cached theorem record keeps of the kernel's theorem: the labels it
    used and whether it rests on an admitted step.  It is not a kernel theorem
    and cannot be cited: a theorem that names it is checked with it."""

    def __init__(self, labels: Iterable[str], admitted: bool):
        self.labels = tuple(labels)
        self.admitted = admitted


def _dump_record(rec: TheoremRecord, base: int) -> dict:
    steps = []
    for s in rec.steps:
        d = {f: getattr(s, f) for f in _STEP_FIELDS}
        d["line"] = s.line - base
        d["span"] = [s.span.line - base, s.span.column, s.span.end_line - base, s.span.end_column] if s.span else None
        steps.append(d)
    th = rec.theorem
    return {"status": rec.status, "seconds": rec.seconds, "steps": steps,
            "labels": list(th.labels) if th is not None else None, "admitted": bool(th.admitted) if th is not None else False}


def _load_record(value: dict, spec: TheoremSpec, source, base: int) -> TheoremRecord:
    rec = TheoremRecord(spec.name, spec.kind, spec.statement, spec.span.line if spec.span else 0,
                        status=value["status"], seconds=float(value["seconds"]))
    for d in value["steps"]:
        s = StepRecord(line=int(d["line"]) + base, **{f: d[f] for f in _STEP_FIELDS})
        if d["span"] is not None:
            a, b, c, e = d["span"]
            s.span = Span(source, a + base, b, c + base, e)
        rec.steps.append(s)
    if value["labels"] is not None:
        rec.theorem = CachedVerdict(value["labels"], value["admitted"])
    return rec


def _theorem_text(spec: TheoremSpec, lines: list[str]) -> str:
    first = spec.span.line if spec.span else 1
    last = spec.end.end_line if spec.end else first
    return "\n".join(lines[first - 1:last])


class CachingChecker(Checker):
    """The checker, with each theorem's record looked up before it is checked
    and stored after (see the module's docstring for the key)."""

    def __init__(self, *args, cache: ProofCache, inputs: dict, cancelled=None, theorems: Optional[dict] = None, **kw):
        super().__init__(*args, **kw)
        self.cancelled = cancelled
        # kernel theorems of earlier checks with this kernel theory, by key (an editor's session)
        self.theorems = theorems if theorems is not None else {}
        self.cache = cache
        self.inputs = inputs
        self.keys: Optional[dict[str, str]] = None
        self.must_check: set[str] = set()
        self.reused: list[str] = []

    def _plan(self) -> None:
        """The keys, once the imports are loaded (their files are inputs too)."""
        self.keys = {}
        inputs = dict(self.inputs, imports=file_state(self.imports.done))
        lines = self.script.source.text.split("\n")
        specs = [i for i in self.script.items if isinstance(i, TheoremSpec)]
        texts = {s.name: _theorem_text(s, lines) for s in specs}
        # the script outside its theorems, each theorem one line in its place
        # (the order of defines and theorems matters; a theorem's length does not)
        outside = list(lines)
        for s in specs:
            first = s.span.line if s.span else 1
            last = s.end.end_line if s.end else first
            outside[first - 1] = f"\0theorem {s.name}"
            for n in range(first, min(last, len(outside))):
                outside[n] = None
        outside = [line for line in outside if line is not None]
        names_before: dict[str, set[str]] = {}
        seen: list[str] = []
        for s in specs:
            words = set(_WORD.findall(texts[s.name]))
            names_before[s.name] = {n for n in seen if n in words}
            seen.append(s.name)

        def cited(name: str, acc: set[str]) -> set[str]:
            for n in names_before[name]:
                if n not in acc:
                    acc.add(n)
                    cited(n, acc)
            return acc

        header = "\n".join(outside)
        for s in specs:
            deps = sorted(cited(s.name, set()))
            self.keys[s.name] = fingerprint("theorem", inputs, header, texts[s.name], [texts[d] for d in deps])
        missing = [s.name for s in specs if self.cache.get("theorem", self.keys[s.name]) is None]
        # a theorem checked again needs the theorems it names as kernel theorems:
        # from this session, or checked again too
        self.must_check = set()
        while missing:
            name = missing.pop()
            if name in self.must_check:
                continue
            self.must_check.add(name)
            missing += [d for d in names_before[name] if self.keys[d] not in self.theorems]

    def check_theorem(self, spec: TheoremSpec) -> TheoremRecord:
        if self.cancelled is not None and self.cancelled():
            raise Cancelled()
        if self.keys is None:
            self._plan()
        key = self.keys.get(spec.name)
        base = spec.span.line if spec.span else 0
        if key is not None and spec.name not in self.must_check:
            value = self.cache.get("theorem", key)
            if value is not None:
                try:
                    rec = _load_record(value, spec, self.script.source, base)
                except (KeyError, TypeError, ValueError):
                    rec = None
                if rec is not None:
                    self.reused.append(spec.name)
                    if key in self.theorems:
                        self.proved[spec.name] = self.theorems[key]
                    return rec
        rec = super().check_theorem(spec)
        if key is not None and spec.name in self.proved:
            self.theorems[key] = self.proved[spec.name]
        if key is not None and not _inconclusive(rec):
            self.cache.put("theorem", key, _dump_record(rec, base))
        return rec


def _inconclusive(rec: TheoremRecord) -> bool:
    """A failure that another run may not repeat (the solver ran out of time,
    answered unknown, was interrupted): not kept."""
    return rec.status != "proved" and any(re.search(r"timeout|timed out|unknown|interrupt|canceled", s.message or "", re.I)
                                          for s in rec.steps)


def theory_files(theory_path: str) -> list[str]:
    return [m.path for m in load_modules(theory_path)]


def check_script_cached(path: str, settings, cache: ProofCache, *, text: Optional[str] = None, cancelled=None,
                        session: Optional[dict] = None):
    """:func:`tr_proofs.proof.checker.check_script` with theorem records and the
    vacuity verdict taken from ``cache`` where their keys are stored.
    Returns the result and the files it read (for :func:`record`).  ``text``:
    the script's text, when it is not the file's (an editor's buffer);
    ``cancelled``: asked before each theorem, :class:`Cancelled` when true;
    ``session``: a dict kept between checks (an editor's), where the kernel
    theory of an unchanged theory and task and the kernel theorems proved
    with it are kept, so that a theorem checked again can cite a cached one."""

    start = time.perf_counter()
    script = parse_script_file(path) if text is None else parse_script_text(text, path)
    try:
        theory = load_theory(script.theory_file)
    except InputError as exc:  # as check_script: an error in the theory points at the theory line
        if any(d.span is None for d in exc.diagnostics):
            raise InputError([Diagnostic(d.severity, d.message, d.span or script.theory_span, d.hint) for d in exc.diagnostics]) from None
        raise
    task = script.task if script.task is not None else theory.task
    if task is None:
        raise InputError.at(script.theory_span, f"{script.theory_path} has no task", "add `task CALL` after the theory line")
    files = [m.path for m in theory.modules]
    imports = Imports()
    inputs = {"files": file_state(files), "task": print_term(task), "settings": settings_part(settings)}
    kernel, theorems = None, None
    if session is not None:
        from ..kernel.theory import KernelTheory

        kernel_key = fingerprint("kernel", inputs["files"], inputs["task"])
        if kernel_key not in session:
            session.clear()  # one theory at a time
            session[kernel_key] = (KernelTheory.load(theory, task), {})
        kernel, theorems = session[kernel_key]
    checker = CachingChecker(script, theory, task, settings, cache=cache, inputs=inputs, imports=imports,
                             cancelled=cancelled, theorems=theorems, kernel=kernel)
    theorems, errors = checker.check()
    files += [script.path] + list(imports.done)
    vacuity = None
    if theorems:
        vkey = fingerprint("vacuity", file_state(m.path for m in theory.modules), print_term(task), settings_part(settings))
        hit = cache.get("vacuity", vkey)
        if hit is not None and hit.get("status") in ("proved", "refuted", "unknown"):
            vacuity = Outcome(hit["status"], hit["method"], labels=tuple(hit["labels"]), notes=list(hit["notes"]))
        else:
            vacuity = theory_vacuity(theory, task, settings=settings)
            if vacuity.status != "unknown":
                cache.put("vacuity", vkey, {"status": vacuity.status, "method": vacuity.method,
                                            "labels": list(vacuity.labels), "notes": list(vacuity.notes)})
    result = CheckResult(path, theory.path, print_term(task), theorems, errors, dict(checker.definitions),
                         time.perf_counter() - start, warnings=checker.warnings_of(theorems), vacuity=vacuity, script=script)
    result.reused = list(checker.reused)
    result.modules = list(theory.modules)
    return result, files


