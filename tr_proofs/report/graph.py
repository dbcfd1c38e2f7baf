"""The regression picture: a TeleoR program as Nilsson draws it, coloured by
what the obligations found.

Each call instance reachable from the task is a cluster; each of its rules is
a node labelled ``j: guard ~> action``.  A node's colour is the verdict of the
rule's regression obligation (the paper's Definition 2)::

    regression(C, j) proved, not vacuous      green    "proved"
    regression(C, j) refuted                  red      "refuted"
    regression(C, j) unknown                  amber    "unknown"
    live_rule(C, j) refuted (never active)    grey     "dead"
    rule 1 (the call's goal rule)             blue     "goal rule"

Edges say what the regression's proof reached.  A regression of rule j
proved by physics progress through ``G((A W B) => F B)`` shows that B comes
true while rule j is active, in a state where rule j is not active; the
obligation's ``reaches`` (:mod:`tr_proofs.obligations.reach`) lists the
earlier rules whose guard is consistent with B there, and rule j has a solid
edge to each that is not dead; an earlier rule for which Z3 could not decide
that has an amber dotted edge marked "?".  A regression proved some other
way (a proof script) and an unknown one say only the claim, an earlier rule
becomes active or C is left: dotted edges to every earlier rule that is not
dead.  A refuted one has a red
self-loop: its counterexample keeps rule j active for ever (or, labelled so,
stops the run with an error).  A rule whose
action calls a procedure has a dashed edge to the callee's cluster.

The DOT text is written by hand (no Python package); Graphviz's ``dot``
renders it to SVG when it is installed.

>>> quote('see(Th, near, _) ~> "x"')
'"see(Th, near, _) ~> \\\\"x\\\\""'
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass, field
from typing import Iterable, Optional

from ..lang import ast as A
from ..lang.printer import print_condition, print_tel_action, print_term

COLOURS = {
    "proved": "#b7e4b0",
    "refuted": "#f4a7a3",
    "unknown": "#f8d98b",
    "dead": "#d0d0d0",
    "goal rule": "#b9d3f0",
}

VERDICTS = tuple(COLOURS)


@dataclass
class RuleNode:
    """One rule of one call instance, with its verdict."""

    id: str  # the DOT node name
    call: str
    index: int  # 1-based
    guard: str
    action: str
    verdict: str
    stops: bool = False  # refuted by a run that stops with an error, not by staying active
    reaches: list[int] = field(default_factory=list)  # earlier rules of the same call
    reach_unknown: list[int] = field(default_factory=list)  # earlier rules the reach check did not decide
    claimed: bool = False  # ``reaches`` is the claim (every earlier live rule), not what a proof reached
    calls: list[str] = field(default_factory=list)  # call texts of callee instances


@dataclass
class Cluster:
    call: str
    rules: list[RuleNode]
    goal_status: Optional[str] = None  # the task's goal obligation, for the task's cluster


@dataclass
class Picture:
    task: str
    clusters: list[Cluster]

    def nodes(self) -> list[RuleNode]:
        return [n for c in self.clusters for n in c.rules]


def quote(text: str) -> str:
    """A DOT string literal."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _short(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _verdict(call: str, j: int, by_id: dict) -> str:
    live = by_id.get(f"live_rule:{call}#{j}")
    if live is not None and live["status"] == "refuted":
        return "dead"
    if j == 1:
        return "goal rule"
    reg = by_id.get(f"regression:{call}#{j}")
    if reg is None:
        return "unknown"
    if reg["status"] == "proved" and reg.get("vacuous"):
        return "dead"
    return reg["status"]


def build_picture(found, task: A.Term, obligations: Iterable[dict]) -> Picture:
    """The picture of ``task``'s call instances (``found``, the program survey
    of :func:`tr_proofs.obligations.generate.survey`) with the verdicts of
    ``obligations`` (the ``obligations`` list of ``tr-prove obligations --json``)."""
    by_id = {o["id"]: o for o in obligations}
    names: dict[str, str] = {}
    clusters: list[Cluster] = []
    for n, inst in enumerate(found.instances):
        names[inst.key] = f"c{n}"
    for inst in found.instances:
        params = inst.params()
        schemas = found.schemas.get(inst.key, [])
        nodes = []
        for j, rule in enumerate(inst.rules, start=1):
            guard = print_condition(A.substitute_condition(rule.guard, params))
            if rule.action is not None:
                action = print_tel_action(_substitute_action(rule.action, params))
            else:
                action = "++ " + ", ".join("…" for _ in rule.pp or ())
            node = RuleNode(f"{names[inst.key]}r{j}", inst.text, j, guard, action, _verdict(inst.text, j, by_id))
            reg = by_id.get(f"regression:{inst.text}#{j}")
            node.stops = bool(reg and (reg.get("counterexample") or {}).get("stops"))
            live = [i for i in range(1, j) if _verdict(inst.text, i, by_id) != "dead"]
            reached = reg.get("reaches") if reg else None
            if node.verdict == "proved" and reached is not None:
                node.reaches = [i for i in live if i in reached["rules"]]
                node.reach_unknown = [i for i in live if i in reached["unknown"]]
            elif node.verdict in ("proved", "unknown"):
                node.reaches, node.claimed = live, True
            schema = schemas[j - 1] if j - 1 < len(schemas) else None
            for o in (schema.outcomes if schema else []):
                if getattr(o, "child", None) is not None and o.child.text not in node.calls:
                    node.calls.append(o.child.text)
            nodes.append(node)
        goal = by_id.get(f"goal:{inst.text}")
        clusters.append(Cluster(inst.text, nodes, goal["status"] if goal is not None else None))
    return Picture(print_term(task), clusters)


def _substitute_action(action: A.TelAction, params: dict) -> A.TelAction:
    from dataclasses import replace

    if action.timed is not None:
        return replace(action, timed=tuple((A.substitute_term(a, params), d) for a, d in action.timed))
    return replace(action, items=tuple(A.substitute_term(i, params) for i in action.items))


def to_dot(picture: Picture) -> str:
    """The picture as DOT text: one ``subgraph cluster_…`` per call instance."""
    first = {c.call: c.rules[0].id for c in picture.clusters if c.rules}
    cluster_of = {c.call: f"cluster_{k}" for k, c in enumerate(picture.clusters)}
    out = [
        "digraph regression {",
        "  compound=true; rankdir=BT; newrank=true;",
        f"  label={quote('regression of ' + picture.task)}; labelloc=t; fontname=\"Helvetica\";",
        '  node [shape=box, style="rounded,filled", fontname="Helvetica", fontsize=10];',
        '  edge [fontname="Helvetica", fontsize=9];',
    ]
    for k, c in enumerate(picture.clusters):
        title = c.call + (f"   (goal {c.goal_status})" if c.goal_status else "")
        out.append(f"  subgraph cluster_{k} {{")
        out.append(f"    label={quote(title)}; style=rounded; color=\"#777777\";")
        for n in c.rules:
            label = f"{n.index}: {_short(n.guard)}\n~> {_short(n.action)}\n[{n.verdict}]"
            tip = f"{n.call} rule {n.index}: {n.verdict}"
            out.append(f"    {n.id} [label={quote(label)}, fillcolor={quote(COLOURS[n.verdict])}, tooltip={quote(tip)}, "
                       f"class={quote('rule ' + n.verdict.replace(' ', '-'))}];")
        # keep the rules in program order, rule 1 on top (rankdir=BT)
        for lower, upper in zip(c.rules[1:], c.rules):
            out.append(f"    {lower.id} -> {upper.id} [style=invis];")
        out.append("  }")
    for c in picture.clusters:
        ids = {n.index: n.id for n in c.rules}
        for n in c.rules:
            if n.verdict == "refuted":
                out.append(f'  {n.id} -> {n.id} [color="#c0392b", label="{"the run stops" if n.stops else "stays active"}", class="stays"];')
            for i in n.reaches:
                if n.claimed:
                    out.append(f'  {n.id} -> {ids[i]} [style=dotted, class="claims"];')
                else:
                    out.append(f'  {n.id} -> {ids[i]} [style=solid, class="reaches"];')
            for i in n.reach_unknown:
                out.append(f'  {n.id} -> {ids[i]} [style=dotted, color="#b7791f", label="?", class="reaches-unknown"];')
            for callee in n.calls:
                target = first.get(callee)
                if target is None:
                    continue
                attrs = "style=dashed, color=\"#555555\", class=\"calls\""
                if callee != c.call:
                    attrs += f", lhead={cluster_of[callee]}"
                out.append(f"  {n.id} -> {target} [{attrs}];")
    out.append("}")
    return "\n".join(out) + "\n"


def dot_program() -> Optional[str]:
    return shutil.which("dot")


class DotFailed(Exception):
    """Graphviz's dot is missing, failed, or took too long: the caller keeps the DOT text."""


def render_svg(dot_text: str, program: Optional[str] = None, timeout: float = 120.0) -> str:
    """Graphviz's SVG of ``dot_text``; :class:`DotFailed` when ``dot`` is
    missing, fails or takes longer than ``timeout`` seconds."""
    program = program or dot_program()
    if program is None:
        raise DotFailed("Graphviz's dot is not installed")
    try:
        done = subprocess.run([program, "-Tsvg"], input=dot_text.encode("utf-8"), capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise DotFailed(f"dot took more than {timeout:g} s") from None
    except OSError as exc:
        raise DotFailed(f"dot could not run: {exc.strerror or exc}") from None
    if done.returncode != 0:
        said = done.stderr.decode("utf-8", "replace").strip()
        raise DotFailed(f"dot failed (exit status {done.returncode})" + (f": {said}" if said else ""))
    return done.stdout.decode("utf-8")


def inline_svg(svg: str) -> str:
    """The ``<svg>`` element alone (no XML declaration, no DOCTYPE, no comments
    before it), to put inside an HTML page."""
    start = svg.find("<svg")
    return svg[start:] if start >= 0 else svg
