"""The open goal at a line of a proof script, as Lean's infoview shows it.

``goals_at(path, line)`` checks the script (every step, through the kernel,
as ``tr-prove check`` does) and returns what the checker had at that line:

- on a step's line, the first open goal and the hypotheses in force when that
  step starts;
- on a line between steps (a comment, a blank line, ``qed``), what the step
  before it left (``no goals`` once its proof is complete);
- on a theorem's line, its statement at state 0 with no hypotheses.

It is the basis of ``tr-prove goals FILE.trp:LINE`` and of the editor
integration (a hover shows the same)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

from ..diagnostics import InputError, Span
from ..lang.printer import print_formula
from ..solver import SolverSettings
from .checker import CheckResult, check_script
from .script import TheoremSpec


@dataclass
class GoalsAt:
    """The answer for one line: the theorem it is in, the step it is at (or
    after), the goal (None: no goal is left there) and its context."""

    path: str
    line: int
    theorem: Optional[str] = None
    step_line: Optional[int] = None
    where: str = "outside any theorem"  # "before the step", "after the step", "the statement"
    goal: Optional[str] = None
    indices: list[str] = field(default_factory=list)
    hypotheses: list[dict] = field(default_factory=list)
    next_case: Optional[str] = None
    status: Optional[str] = None  # of the step at the line

    def to_json(self) -> dict:
        return {"file": self.path, "line": self.line, "theorem": self.theorem, "step_line": self.step_line,
                "where": self.where, "goal": self.goal, "indices": self.indices, "hypotheses": self.hypotheses,
                "next_case": self.next_case, "step_status": self.status}

    def render(self) -> str:
        head = f"{self.path}:{self.line}: "
        if self.theorem is None:
            return head + "not inside a theorem's proof"
        lines = [head + f"theorem {self.theorem}, {self.where}" + (f" on line {self.step_line}" if self.step_line else "")]
        if self.where == "not checked":
            lines.append("  not checked: the step belongs to a failed step above it (tr-prove check says which)")
            return "\n".join(lines)
        if self.goal is None:
            lines.append("  no goals: the proof is complete here")
            return "\n".join(lines)
        for ix in self.indices:
            lines.append(f"  {ix}")
        for h in self.hypotheses:
            lines.append(f"  {h['name']}: {h['fact']}")
        if self.next_case:
            lines.append(f"  (next: {self.next_case})")
        lines.append("  ⊢ " + self.goal)
        return "\n".join(lines)


def goals_at(path: str, line: int, settings: SolverSettings = SolverSettings(),
             result: Optional[CheckResult] = None) -> GoalsAt:
    """The goal and hypotheses at ``line`` of the script at ``path``.  A
    ``result`` of an earlier check of the same file may be passed in (an
    editor asks for many lines of one version of a file)."""
    if line < 1:
        raise InputError.at(None, f"{path}: line {line}: lines count from 1")
    if result is None:
        result = check_script(path, settings)
    script = result.script
    total = len(script.source.text.splitlines())
    if line > total:
        raise InputError.at(Span.point(script.source, max(total, 1), 1), f"the script has {total} lines, not {line}")
    out = GoalsAt(path, line)
    spec = next((t for t in script.items if isinstance(t, TheoremSpec) and t.span is not None
                 and t.span.line <= line <= (t.end.end_line if t.end is not None else t.span.end_line)), None)
    if spec is None:
        return out
    record = next(r for r in result.theorems if r.name == spec.name and r.line == spec.span.line)
    out.theorem = spec.name
    last = [s for s in record.steps if s.kind != "theorem" and s.line <= line]
    if last and last[-1].status == "skipped" and last[-1].before is None:
        # a step the checker did not run: it belongs to a failed step before it
        out.where, out.step_line, out.status = "not checked", last[-1].line, "skipped"
        return out
    steps = [s for s in last if s.before is not None or s.kind == "qed"]
    at = [s for s in steps if s.line == line and s.before is not None]
    if at:
        step, context, out.where = at[0], at[0].before, "before the step"
        out.status = step.status
    elif steps and steps[-1].before is not None:
        step, context, out.where = steps[-1], steps[-1].after, "after the step"
    else:
        out.where = "the statement"
        out.goal = print_formula(spec.statement) + " at 0"
        return out
    out.step_line = step.line
    if context is not None:
        out.goal, out.indices, out.hypotheses, out.next_case = (context["goal"], list(context["indices"]),
                                                                 list(context["hypotheses"]), context["next_case"])
    return out


def parse_location(text: str) -> tuple[str, int]:
    """``FILE.trp:LINE`` as the command line gives it."""
    path, sep, line = text.rpartition(":")
    if not sep or not path or not line.isdigit():
        raise InputError.at(None, f"{text}: give the place as FILE.trp:LINE")
    if not path.endswith(".trp"):
        raise InputError.at(None, f"{path}: a proof script ends in .trp")
    return path, int(line)
