"""Self-contained HTML pages: the obligations report and a derivation.

Nothing on a page is fetched: the style sheet is inline, the regression
picture is Graphviz's SVG put inside the page, the plots are SVG written
here, and formulas are MathML (which browsers render natively); there is no
script.

The report (:func:`report_page`) has the summary, the regression picture, a
table with a row per obligation (``tr.obligation``, its status in
``data-status``, as ``--json`` reports it), and every counterexample as a
timeline: a row per step with the environment before and after, the
percepts, the rule firings, the actions and the control actions; the step the
loop goes back to is marked ↺ (``tr.loop-start``) and the step where the
property fails is highlighted (``tr.violation``).  Each numeric environment
variable is plotted over the lasso's environment sequence ε₁ ε′₁ ε₂ ε′₂ …

The step where a lasso violates an obligation (:func:`violating_step`):

=================  ========================================================
regression(C, j)   the first step from which rule j of C is active at every
progress(C, j)     later step, the loop included (F ¬active never comes)
goal(T)            step 1: no step of the lasso has rule 1 of T active
completeness(C)    the first step at which C has no active rule
a run that stops   the step at which it stops
=================  ========================================================

>>> steps = [{"firings": [{"call": "p", "rule": 1}]}, {"firings": [{"call": "p", "rule": 2}]}]
>>> violating_step({"kind": "regression", "call": "p", "rule": 2}, {"steps": steps, "loop_start": 2})
2
"""

from __future__ import annotations

import html
import re
from fractions import Fraction
from typing import Optional

from ..lang.printer import print_formula
from .explain import _label_words, untyped

STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
h1 { font-size: 1.4em; } h2 { font-size: 1.2em; margin-top: 1.6em; } h3 { font-size: 1.05em; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
code, .term { font-family: ui-monospace, monospace; }
.status { font-weight: bold; }
.status.status-proved { color: #1e7b34; } .status.status-refuted { color: #b42318; } .status.status-unknown { color: #a15c00; }
tr.obligation.status-refuted td { background: #fdf0ef; } tr.obligation.status-unknown td { background: #fff7e6; }
.badge { display: inline-block; padding: 0.1em 0.6em; border-radius: 0.8em; margin-right: 0.4em; font-weight: bold; }
.badge.proved { background: #b7e4b0; } .badge.refuted { background: #f4a7a3; } .badge.unknown { background: #f8d98b; }
tr.loop-start td:first-child { border-left: 4px solid #3366cc; }
tr.violation td { background: #fde2e1; }
tr.pending td:last-child { border-right: 4px solid #a15c00; }
tr.elided td { color: #555; font-style: italic; background: #f7f7f7; }
.violation-label { color: #b42318; font-weight: bold; }
.pending-label { color: #a15c00; }
.glance li { margin: 0.15em 0; }
.picture { overflow: auto; border: 1px solid #ddd; padding: 0.5em; max-height: 80vh; }
.plots svg { margin: 0.3em 1em 0.3em 0; border: 1px solid #eee; }
.derivation ol { list-style: none; padding-left: 0; } .derivation li { margin: 0.2em 0; }
.derivation .num { display: inline-block; width: 2.5em; text-align: right; margin-right: 0.6em; color: #555; }
.derivation .why { color: #555; font-style: italic; margin-left: 1em; }
.derivation .heading { font-style: italic; margin-top: 0.4em; }
.failed { color: #b42318; }
"""


def esc(text) -> str:
    return html.escape(str(text), quote=True)


def page(title: str, body: list[str]) -> str:
    return "\n".join([
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{esc(title)}</title>",
        f"<style>{STYLE}</style>",
        "</head>",
        "<body>",
        *body,
        "</body>",
        "</html>",
        "",
    ])


# ------------------------------------------------------------------ the report


def obligation_title(o: dict) -> str:
    what = o["kind"] + (f" rule {o['rule']}" if o.get("rule") is not None else "")
    return f"{what} of {o['call']}" if o.get("call") else what


def _anchor(n: int) -> str:
    return f"cex-{n}"


def _glance(doc: dict) -> list[str]:
    """The story in a few lines: per call, what its regressions and its goal came to."""
    out = ['<ul class="glance">']
    calls: dict[str, list[tuple[int, dict]]] = {}
    for n, o in enumerate(doc["obligations"]):
        if o.get("call") and o["kind"] in ("regression", "goal", "completeness"):
            calls.setdefault(o["call"], []).append((n, o))
    for call, obs in calls.items():
        parts = []
        for n, o in obs:
            if o["kind"] == "regression":
                what = f"rule {o['rule']}" + (" (vacuous: never active)" if o.get("vacuous") else "")
            else:
                what = o["kind"]
            link = f' (<a href="#{_anchor(n)}">timeline</a>)' if o.get("counterexample") else ""
            parts.append(f'<span class="status status-{esc(o["status"])}">{esc(what)} {esc(o["status"])}</span>{link}')
        out.append(f'<li><code>{esc(call)}</code>: ' + ", ".join(parts) + "</li>")
    out.append("</ul>")
    return out


def report_page(doc: dict, svg: Optional[str], dot_text: str, dot_note: str = "") -> str:
    """The report page of an obligations run: ``doc`` is the document that
    ``tr-prove obligations --json`` prints, ``svg`` the regression picture
    (None when Graphviz is missing: ``dot_text`` is shown instead)."""
    c = doc["summary"]
    title = f"Obligations of {doc['task']} in {doc['theory']}"
    body = [f"<h1>{esc(title)}</h1>"]
    body.append(f"<p>bound {esc(doc['bound'])}, z3 {esc(doc['z3_version'])}, {esc(doc['seconds'])} s</p>")
    body.append('<p class="summary">'
                f'{len(doc["obligations"])} obligations: '
                f'<span class="badge proved">{c["proved"]} proved</span>'
                f'<span class="badge refuted">{c["refuted"]} refuted</span>'
                f'<span class="badge unknown">{c["unknown"]} unknown</span></p>')
    dead = [o for o in doc["obligations"] if o["kind"] == "live_rule" and o["status"] == "refuted"]
    if dead:
        body.append(f"<p>{len(dead)} dead rule{'s' if len(dead) != 1 else ''} (a warning, not a failure): "
                    + ", ".join(f"rule {o['rule']} of <code>{esc(o['call'])}</code>" for o in dead) + "</p>")
    if doc.get("not_encoded"):
        body.append("<p>not encoded: " + "; ".join(esc(p) for p in doc["not_encoded"]) + "</p>")
    body.append("<h2>At a glance</h2>")
    body.extend(_glance(doc))
    body.append('<h2 id="picture">The regression picture</h2>')
    body.append("<p>A cluster per call instance, a node per rule (rule 1 on top). Green: regression proved; "
                "red: refuted (it stays active for ever on a counterexample); amber: unknown; grey: dead (never "
                "active); blue: the goal rule. A solid edge goes to the earlier rules whose guard can hold where "
                "the proof of a regression reaches its physics assumption's B (an amber dotted one marked ? where Z3 "
                "could not tell); dotted edges, to every earlier rule, are only the claim of a regression that is "
                "unknown or proved another way; a dashed edge is a call.</p>")
    if svg is not None:
        body.append('<div class="picture">' + svg + "</div>")
    else:
        body.append(f"<p>{esc(dot_note)}</p>")
        body.append("<pre>" + esc(dot_text) + "</pre>")
    body.append('<h2 id="obligations">Obligations</h2>')
    body.extend(_table(doc))
    cexs = [(n, o) for n, o in enumerate(doc["obligations"]) if o.get("counterexample")]
    if cexs:
        body.append('<h2 id="counterexamples">Counterexamples</h2>')
        for n, o in cexs:
            body.extend(_timeline(n, o))
    return page(title, body)


def _table(doc: dict) -> list[str]:
    out = ['<table class="obligations">',
           "<thead><tr><th>#</th><th>call</th><th>obligation</th><th>status</th><th>method</th>"
           "<th>assumptions used</th><th>seconds</th><th>notes</th></tr></thead>", "<tbody>"]
    for n, o in enumerate(doc["obligations"]):
        status = o["status"] + (" (vacuous)" if o.get("vacuous") else "")
        if o["kind"] == "live_rule" and o["status"] == "refuted":
            status += " (dead rule)"
        what = o["kind"] + (f" rule {o['rule']}" if o.get("rule") is not None else "")
        notes = list(o.get("notes") or [])
        if o.get("proof_script"):
            notes.insert(0, f"by the proof script {o['proof_script']}")
        if o.get("reaches") is not None:
            notes.insert(0, reaches_note(o["reaches"]))
        if o.get("saved_counterexample"):
            notes.append(f"saved as {o['saved_counterexample']}")
        if o.get("counterexample"):
            notes.append(f'<a href="#{_anchor(n)}">counterexample</a>')
        notes_html = "<br>".join(x if x.startswith("<a ") else esc(x) for x in notes)
        used = ", ".join(o.get("assumptions_used") or [])
        out.append(f'<tr class="obligation status-{esc(o["status"])}" data-id="{esc(o["id"])}" data-status="{esc(o["status"])}">'
                   f"<td>{n + 1}</td><td><code>{esc(o.get('call') or '(the theory)')}</code></td><td>{esc(what)}</td>"
                   f'<td class="status status-{esc(o["status"])}">{esc(status)}</td><td>{esc(o["method"])}</td>'
                   f"<td>{esc(used)}</td><td>{o['seconds']:.2f}</td><td>{notes_html}</td></tr>")
    out += ["</tbody>", "</table>"]
    return out


def reaches_note(reaches: dict) -> str:
    """The table's note on the rules a proved regression reaches.

    >>> reaches_note({"through": "(4)", "becomes_true": "b", "rules": [1, 3], "unknown": [2]})
    'reaches rules 1, 3 (the guards that can hold where b, by (4), holds); rule 2 undecided'
    """
    def rules(ns: list) -> str:
        return ("rule " if len(ns) == 1 else "rules ") + ", ".join(str(n) for n in ns)

    where = f"{reaches['becomes_true']}, by {reaches['through']}"
    if reaches["rules"]:
        text = f"reaches {rules(reaches['rules'])} (the guards that can hold where {where}, holds)"
    else:
        text = f"no earlier guard can hold where {where}, holds"
    if reaches["unknown"]:
        text += f"; {rules(reaches['unknown'])} undecided"
    return text


def _active(step: dict, call: str, rule: int) -> bool:
    return any(f.get("call") == call and f.get("rule") == rule for f in step.get("firings", []))


def violating_step(o: dict, cex: dict) -> Optional[int]:
    """The step (from 1) at which the lasso ``cex`` violates obligation
    ``o``, as the module docstring says; None when none is singled out."""
    steps = cex["steps"]
    if cex.get("stops"):
        return cex["stops"]["step"]
    kind, call, rule = o["kind"], o.get("call"), o.get("rule")
    if kind in ("regression", "progress") and call is not None and rule is not None:
        loop = cex["loop_start"]
        loop_active = all(_active(s, call, rule) for s in steps[loop - 1:])
        if not loop_active:
            return None
        first = len(steps)
        for k in range(len(steps), 0, -1):
            if _active(steps[k - 1], call, rule):
                first = k
            else:
                break
        return min(first, loop)
    if kind == "goal":
        return 1
    if kind == "completeness":
        for k, s in enumerate(steps, start=1):
            if s.get("stuck_call") is not None or not s.get("complete", True):
                return k
    return None


def _cell(items) -> str:
    if not items:
        return "–"
    return "<br>".join(f'<span class="term">{esc(x)}</span>' for x in items)


def _env(env: dict) -> str:
    return _cell([f"{k} = {v}" for k, v in env.items()])


def timeline_head(control: bool = True, extra: tuple = ()) -> str:
    """The timeline table's opening and head row: a row per step, its
    environment before and after, percepts, rule firings, actions (and the
    control actions when ``control``), then the ``extra`` columns."""
    heads = ["step", "env before (ε)", "percepts", "rule firings", "actions"] + (["control actions"] if control else [])
    heads += ["env after (ε′)", *extra]
    return '<table class="timeline"><thead><tr>' + "".join(f"<th>{esc(h)}</th>" for h in heads) + "</tr></thead>"


def step_cells(s: dict, firings: list, control: bool = True) -> str:
    """A timeline row's cells after the step's own: ``s`` a step as a
    counterexample (or a monitored log) has it, ``firings`` as text."""
    return (f"<td>{_env(s.get('env', {}))}</td>"
            f"<td>{_cell(s.get('percepts', [])) if s.get('percepts') else '[]'}</td><td>{_cell(firings)}</td>"
            f"<td>{_cell(s.get('actions', [])) if s.get('actions') else '()'}</td>"
            + (f"<td>{_cell(s.get('control', []))}</td>" if control else "")
            + f"<td>{_env(s.get('env_after', {}))}</td>")


def _timeline(n: int, o: dict) -> list[str]:
    cex = o["counterexample"]
    steps = cex["steps"]
    loop = cex["loop_start"]
    bad = violating_step(o, cex)
    out = [f'<section class="counterexample" id="{_anchor(n)}" data-id="{esc(o["id"])}">',
           f"<h3>{esc(obligation_title(o))}: refuted</h3>",
           f"<p>{esc(o['method'])}</p>",
           timeline_head(), "<tbody>"]
    for k, s in enumerate(steps, start=1):
        classes = ["step"] + (["loop-start"] if k == loop and not cex.get("stops") else []) + (["violation"] if k == bad else [])
        mark = f"{k}" + (' <span class="loop-mark" title="the loop goes back to this step">↺</span>' if "loop-start" in classes else "")
        if k == bad:
            mark += ' <span class="violation-mark" title="the property fails here">✗</span>'
        firings = [f"{f['call']} rule {f['rule']}" for f in s.get("firings", [])]
        if s.get("stuck_call"):
            firings.append(f"{s['stuck_call']}: no rule can fire")
        out.append(f'<tr class="{" ".join(classes)}" data-step="{k}"><td>{mark}</td>{step_cells(s, firings)}</tr>')
    out += ["</tbody>", "</table>"]
    if cex.get("stops"):
        stop = cex["stops"]
        out.append(f"<p>At step {stop['step']}, on the percepts [{esc(', '.join(stop['percepts']))}], "
                   f"the run stops: {esc(stop['error'])}</p>")
    else:
        out.append(f"<p>After step {len(steps)} the trace goes back to step {loop} (marked ↺) and repeats for ever.</p>")
    if bad is not None:
        out.append(f"<p>The property fails at step {bad} (highlighted).</p>")
    if cex.get("rigid"):
        out.append("<p>with " + ", ".join(f"<code>{esc(k)} = {esc(v)}</code>" for k, v in cex["rigid"].items()) + "</p>")
    plots = env_plots(cex)
    if plots:
        out.append('<div class="plots">' + "".join(plots) + "</div>")
    out.append("</section>")
    return out


def number(text: str) -> Optional[Fraction]:
    """A decoded number (``1.5``, ``-3``, ``7/2``) as a fraction; None for
    anything else (``true``, an atom).

    >>> number("7/2"), number("0.5"), number("true")
    (Fraction(7, 2), Fraction(1, 2), None)
    """
    if not re.fullmatch(r"-?\d+(\.\d+)?(/\d+)?", text.strip()):
        return None
    try:
        return Fraction(text.strip())
    except (ValueError, ZeroDivisionError):
        return None


def env_plots(cex: dict, width: int = 320, height: int = 110) -> list[str]:
    """One small SVG line plot per numeric environment variable over the
    lasso's environment sequence (ε and ε′ of each step), the loop-back drawn
    as a dashed arrow to the position of the loop's first ε."""
    steps = cex["steps"]
    if not steps:
        return []
    names = list(dict.fromkeys(k for s in steps for k in list(s.get("env", {})) + list(s.get("env_after", {}))))
    out = []
    for name in names:
        values: list[Optional[Fraction]] = []
        for s in steps:
            values.append(number(s.get("env", {}).get(name, "")))
            values.append(number(s.get("env_after", {}).get(name, "")))
        if not any(v is not None for v in values) or any(v is None for v in values):
            continue
        labels = [("ε" if i % 2 == 0 else "ε′") + str(i // 2 + 1) for i in range(len(values))]
        out.append(plot_svg(name, values, labels, width, height, loop_start=cex["loop_start"]))
    return out


def plot_svg(name: str, values: list[Fraction], labels: list[str], width: int, height: int,
             loop_start: Optional[int] = None, marked: Optional[dict] = None, breaks: tuple = (),
             what: str = "the lasso") -> str:
    """An SVG line plot of ``values`` (position i labelled ``labels[i]``):
    with ``loop_start``, the loop-back as a dashed arrow to that step's first
    ε; ``marked`` maps a position (a half one: between two) to a note and draws a red line there
    (``line.violation-mark``); ``breaks`` are the positions after which
    positions were left out (a grey dashed line)."""
    left, right, top, bottom = 44, 12, 18, 22
    lo, hi = min(values), max(values)
    span = (hi - lo) or Fraction(1)
    n = len(values)

    def x(i: int) -> float:
        return left + (width - left - right) * (i / max(n - 1, 1))

    def y(v: Fraction) -> float:
        return top + (height - top - bottom) * float(1 - (v - lo) / span) if hi != lo else (top + height - bottom) / 2

    points = " ".join(f"{x(i):.1f},{y(v):.1f}" for i, v in enumerate(values))
    parts = [f'<svg class="env-plot" data-var="{esc(name)}" xmlns="http://www.w3.org/2000/svg" width="{width}" '
             f'height="{height}" viewBox="0 0 {width} {height}" role="img" aria-label="{esc(name)} over {esc(what)}">',
             f'<text x="{left}" y="12" font-size="11" font-family="sans-serif">{esc(name)}</text>',
             f'<text x="4" y="{top + 4}" font-size="9" font-family="sans-serif">{esc(_num_text(hi))}</text>',
             f'<text x="4" y="{height - bottom}" font-size="9" font-family="sans-serif">{esc(_num_text(lo))}</text>',
             f'<line x1="{left}" y1="{height - bottom}" x2="{width - right}" y2="{height - bottom}" stroke="#bbb"/>',
             f'<polyline fill="none" stroke="#3366cc" stroke-width="1.5" points="{points}"/>']
    for i in breaks:
        mid = (x(i) + x(i + 1)) / 2
        parts.append(f'<line class="elided" x1="{mid:.1f}" y1="{top}" x2="{mid:.1f}" y2="{height - bottom}" stroke="#999" '
                     f'stroke-dasharray="2,3"><title>steps left out</title></line>')
    for i, note in (marked or {}).items():
        parts.append(f'<line class="violation-mark" x1="{x(i):.1f}" y1="{top}" x2="{x(i):.1f}" y2="{height - bottom}" '
                     f'stroke="#b42318" stroke-width="1.5"><title>{esc(note)}</title></line>')
    for i, v in enumerate(values):
        label = labels[i]
        parts.append(f'<circle cx="{x(i):.1f}" cy="{y(v):.1f}" r="2.5" fill="#3366cc"><title>{esc(label)}: {esc(_num_text(v))}</title></circle>')
        if n <= 16:
            parts.append(f'<text x="{x(i):.1f}" y="{height - 8}" font-size="8" text-anchor="middle" font-family="sans-serif">{esc(label)}</text>')
    if loop_start is not None:
        back = 2 * (loop_start - 1)
        ax, bx = x(n - 1), x(back)
        parts.append(f'<path d="M{ax:.1f},{height - bottom + 2} C{ax:.1f},{height - 2} {bx:.1f},{height - 2} {bx:.1f},{height - bottom + 2}" '
                     f'fill="none" stroke="#999" stroke-dasharray="3,2"><title>the loop goes back to step {loop_start}</title></path>')
    parts.append("</svg>")
    return "".join(parts)


def _num_text(v: Fraction) -> str:
    if v.denominator == 1:
        return str(v.numerator)
    as_float = float(v)
    return f"{as_float:g}" if Fraction(as_float).limit_denominator(10**6) == v else f"{v.numerator}/{v.denominator}"


# ----------------------------------------------------------- the derivation page

_WHERE = re.compile(r"(β|ε′|ε|τ)_(\{[^}]*\}|\w+)\s*⊨\s*")
_TOKEN = re.compile(r"\s+|(?P<num>\d+(?:\.\d+)?)|(?P<name>[A-Za-z_][A-Za-z0-9_]*′?'?)|(?P<sym>.)")
_OPERATORS = set("⊨∧∨¬⇒⇔∀∃=≠<>≤≥()[],.:+-*/|⊢")
_TEMPORAL = {"G", "F", "X", "U", "W"}
_BOLD = {"bel", "do"}


def mathml_formula(text: str) -> str:
    """A formula printed in Unicode (as ``explain`` prints it) as MathML
    tokens: names italic, ``bel``/``do`` and the temporal operators upright
    bold, ``β_i``-style subscripts as ``msub``.

    >>> mathml_formula("β_i ⊨ F p")
    '<math><mrow><msub><mi>β</mi><mi>i</mi></msub><mo>⊨</mo><mo mathvariant="bold">F</mo><mi>p</mi></mrow></math>'
    """
    return "<math><mrow>" + _mathml_tokens(text) + "</mrow></math>"


def _mathml_tokens(text: str) -> str:
    out = []
    pos = 0
    while pos < len(text):
        m = _WHERE.match(text, pos)
        if m:
            sub = m.group(2).strip("{}")
            out.append(f"<msub><mi>{esc(m.group(1))}</mi><mrow>{_mathml_tokens(sub)}</mrow></msub>"
                       if len(sub) > 1 else f"<msub><mi>{esc(m.group(1))}</mi><mi>{esc(sub)}</mi></msub>")
            out.append("<mo>⊨</mo>")
            pos = m.end()
            continue
        t = _TOKEN.match(text, pos)
        pos = t.end()
        if t.group("num"):
            out.append(f"<mn>{t.group('num')}</mn>")
        elif t.group("name"):
            name = t.group("name")
            following = text[pos:pos + 1]
            if name in _TEMPORAL and following in (" ", "(", "¬", ""):
                out.append(f'<mo mathvariant="bold">{name}</mo>')
            elif name in _BOLD and following == " ":
                out.append(f'<mi mathvariant="bold">{name}</mi><mspace width="0.3em"/>')
            else:
                out.append(f"<mi>{esc(name)}</mi>")
        elif t.group("sym"):
            sym = t.group("sym")
            if sym in "()[]":
                out.append(f'<mo stretchy="false">{sym}</mo>')  # brackets keep the text's size
            else:
                tag = "mo" if sym in _OPERATORS else "mi"
                out.append(f"<{tag}>{esc(sym)}</{tag}>")
    return "".join(out).replace("<mrow></mrow>", "")


def _claim_html(claim: str) -> str:
    """Prose stays text; each ``WHERE ⊨ formula`` part becomes MathML."""
    matches = list(_WHERE.finditer(claim))
    if not matches:
        return esc(claim)
    out = [esc(claim[: matches[0].start()])]
    for k, m in enumerate(matches):
        end = matches[k + 1].start() if k + 1 < len(matches) else len(claim)
        piece = claim[m.start():end]
        tail = ""
        if k + 1 < len(matches) and piece.endswith(" or "):
            piece, tail = piece[:-4], " or "
        elif k + 1 == len(matches):
            stripped = piece.rstrip()
            if stripped.endswith("."):
                piece, tail = stripped[:-1], "."
        out.append(mathml_formula(piece) + esc(tail))
    return "".join(out)


def derivation_page(derivations, result) -> str:
    """``tr-prove explain --format html``: each theorem as a numbered
    derivation, the claims in MathML, the justifications beside them."""
    title = f"Derivations of {result.path}"
    body = [f"<h1>{esc(title)}</h1>",
            f"<p>Checked against <code>{esc(result.theory_path)}</code>, task <code>{esc(result.task)}</code>.</p>"]
    defs = getattr(result, "definitions", {}) or {}
    if defs:
        body.append("<p>Where " + "; ".join(f"<code>{esc(k)}</code> stands for {mathml_formula(print_formula(untyped(v), unicode=True))}"
                                            for k, v in defs.items()) + ".</p>")
    for d in derivations:
        body.append(f'<section class="derivation" data-name="{esc(d.name)}" data-status="{esc(d.status)}">')
        body.append(f"<h2>{esc(d.kind.capitalize())} <code>{esc(d.name)}</code></h2>")
        body.append(f'<p class="statement">{mathml_formula(d.statement)}</p>')
        body.append("<ol>")
        for ln in d.lines:
            pad = f' style="margin-left: {1.5 * ln.depth:.1f}em"' if ln.depth else ""
            if ln.heading:
                body.append(f'<li class="heading"{pad}>{_claim_html(ln.claim)}</li>')
                continue
            cls = "step" + ("" if ln.status in ("proved", "ok", "") else " failed")
            why = f'<span class="why">[{esc(ln.justification)}]</span>' if ln.justification else ""
            note = f' <span class="note">({esc(ln.note)})</span>' if ln.note else ""
            body.append(f'<li class="{cls}" data-number="{ln.number}" data-status="{esc(ln.status)}"{pad}>'
                        f'<span class="num">{ln.number}.</span>{_claim_html(ln.claim)}{why}{note}</li>')
        body.append("</ol>")
        used = f" Assumptions used: {esc(_label_words(d.labels))}." if d.labels else ""
        body.append("<p>" + ("∎" if d.status == "proved" else f'<span class="failed">{esc(d.status)}</span>') + used + "</p>")
        body.append("</section>")
    return page(title, body)
