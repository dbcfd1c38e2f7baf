"""``tr-prove monitor --html DIR``: the page of a monitored run.

One self-contained page (the style sheet of :mod:`.html`, SVG plots, no
script, nothing fetched): the table per assumption as ``--json`` reports it
(``tr.assumption``, its status in ``data-status``), the conformance of the
actions, and the run as a timeline.  The timeline shows only the steps that
:class:`~tr_proofs.monitor.timeline.Timeline` kept (around each violation
and the start of each pending eventuality); each range left out is one
``tr.elided`` row saying how many steps it holds.  A violated step is
``tr.violation`` with the assumptions it breaks in ``data-labels`` and in
its last cell; from the start of a pending eventuality to the end of the log
the rows are ``tr.pending`` (the start one ``tr.pending-start``).  Each
numeric environment variable is plotted over the shown steps' ε ε′, each
violated step a red line, each range left out a grey dashed one.
"""

from __future__ import annotations

from typing import Optional

from .html import esc, number, page, plot_svg, step_cells, timeline_head


def monitor_page(doc: dict, rows: dict, timeline) -> str:
    """``doc`` is what ``tr-prove monitor --json`` prints; ``rows`` the kept
    steps (step number to a finding as the JSON has them); ``timeline`` the
    :class:`~tr_proofs.monitor.timeline.Timeline` of the run."""
    title = f"Monitor: {doc['log']} against {doc['theory']}"
    body = [f"<h1>{esc(title)}</h1>",
            f"<p>task <code>{esc(doc['task'])}</code>, {doc['steps']} steps over {doc['duration_seconds']:.6g} s: "
            f'<span class="status status-{"refuted" if doc["status"] == "violated" else "proved"}">{esc(doc["status"])}</span></p>',
            '<h2 id="assumptions">Assumptions</h2>', *_assumptions(doc),
            '<h2 id="conformance">Conformance of the actions</h2>', *_conformance(doc["conformance"]),
            '<h2 id="timeline">The run</h2>', *_timeline(rows, timeline)]
    return page(title, body)


def _values(table: dict) -> str:
    return ", ".join(f"{k} = {v}" for k, v in table.items())


def _first(f: Optional[dict]) -> str:
    if f is None:
        return "–"
    parts = [f'<a href="#step-{f["step"]}">step {f["step"]}</a>, t = {f["time"]:g} s']
    if f.get("position"):
        parts.append(f"in {esc(f['position'])}")
    if f.get("since_step") is not None and f["since_step"] != f["step"]:
        parts.append(f"open since step {f['since_step']}")
    parts.append(f"ε: <span class=\"term\">{esc(_values(f['env']))}</span>")
    parts.append(f"ε′: <span class=\"term\">{esc(_values(f['env_after']))}</span>")
    parts.append(f"actions: <span class=\"term\">{esc(', '.join(f['actions']) or '()')}</span>")
    return "<br>".join(parts)


def _status_class(status: str) -> str:
    return {"violated": "refuted", "pending": "unknown", "holds": "proved"}.get(status, "unknown")


def _assumptions(doc: dict) -> list[str]:
    out = ['<table class="assumptions">',
           "<thead><tr><th>assumption</th><th>kind</th><th>formula</th><th>checked</th><th>status</th>"
           "<th>steps checked</th><th>violations</th><th>first violation</th><th>pending</th></tr></thead>", "<tbody>"]
    for a in doc["assumptions"]:
        pending = "<br>".join(f"<span class=\"term\">{esc(p['open'])}</span> since step {p['since_step']} "
                              f"(t = {p['since_time']:g} s), for {p['seconds']:.6g} s" for p in a["pending"]) or "–"
        out.append(f'<tr class="assumption status-{_status_class(a["status"])}" data-label="{esc(a["label"])}" '
                   f'data-status="{esc(a["status"])}"><td>{esc(a["label"])}</td><td>{esc(a["kind"])}</td>'
                   f'<td class="term">{esc(a["formula"])}</td><td>{esc(a["checked_by"])}</td>'
                   f'<td class="status status-{_status_class(a["status"])}">{esc(a["status"])}</td>'
                   f'<td>{a["steps_checked"]}</td><td>{a["violations"]}</td><td>{_first(a["first_violation"])}</td>'
                   f"<td>{pending}</td></tr>")
    out += ["</tbody>", "</table>"]
    return out


def _conformance(conf: dict) -> list[str]:
    if not conf["steps_checked"] and not conf["program_stuck"]:
        return ["<p>The log has no actions: the program's are not compared.</p>"]
    out = [f'<p class="conformance" data-differences="{conf["differences"]}">{conf["steps_checked"]} steps compared, '
           f'{conf["differences"]} differences, the program stuck at {conf["program_stuck"]} steps.</p>']
    f = conf["first_difference"]
    if f is not None:
        out.append(f'<p>First at <a href="#step-{f["step"]}">step {f["step"]}</a> (t = {f["time"]:g} s): '
                   f"{esc(f.get('message', ''))}</p><ul>")
        if "logged_actions" in f:
            rule = f["logged_rule"] or "no rule of the program gives them"
            out.append(f"<li>logged: <span class=\"term\">{esc(', '.join(f['logged_actions']) or '()')}</span>, "
                       f"from <span class=\"term\">{esc(rule)}</span></li>")
        out.append(f"<li>program: <span class=\"term\">{esc(', '.join(f['actions']) or '()')}</span>, "
                   f"by <span class=\"term\">{esc(f['firings'] or 'no rule')}</span></li></ul>")
    return out


def _timeline(rows: dict, timeline) -> list[str]:
    shown = sorted(rows)
    elided = timeline.elided(shown)
    pending = sorted(timeline.pending, key=lambda p: p["since_step"])
    total = (timeline.last - timeline.first + 1) if timeline.first is not None else 0
    out = [f'<p class="timeline-summary">{len(shown)} of {total} steps shown: the {timeline.around} before and after '
           f"each violation and each start of a pending eventuality"
           + (f"; {sum(b - a + 1 for a, b in elided)} left out in {len(elided)} ranges" if elided else "") + ".</p>"]
    if timeline.unshown_marks:
        out.append(f"<p>Only the first {timeline.max_marks} violations are marked; {timeline.unshown_marks} more are "
                   "counted in the table above, not shown.</p>")
    for p in pending:
        out.append(f'<p class="pending-label">{esc(p["label"])} pending from step {p["since_step"]} to the end: '
                   f'<span class="term">{esc(p["open"])}</span> for {p["seconds"]:.6g} s.</p>')
    out += [timeline_head(control=False, extra=("findings",)), "<tbody>"]
    gaps = {a: b for a, b in elided}
    position = timeline.first if timeline.first is not None else 0
    for k in shown:
        if position in gaps:
            out.append(_elided_row(position, gaps[position], pending))
        out.append(_row(k, rows[k], timeline.marks.get(k, []), pending))
        position = k + 1
    if position in gaps:
        out.append(_elided_row(position, gaps[position], pending))
    out += ["</tbody>", "</table>"]
    plots = _plots(shown, rows, timeline.marks, {a for a, _ in elided})
    if plots:
        out.append('<div class="plots">' + "".join(plots) + "</div>")
    return out


def _elided_row(first: int, last: int, pending: list) -> str:
    count = last - first + 1
    what = f"step {first}" if count == 1 else f"steps {first}–{last}"
    open_ = [p["label"] for p in pending if p["since_step"] < first]
    note = f"; {', '.join(open_)} pending throughout" if open_ else ""
    return (f'<tr class="elided" data-first="{first}" data-last="{last}"><td colspan="7">{what} '
            f"({count} step{'s' if count != 1 else ''}) not shown: no violation there{esc(note)}</td></tr>")


def _row(k: int, f: dict, labels: list, pending: list) -> str:
    classes = ["step"]
    findings = []
    mark = f"{k}<br><small>t = {f['time']:g} s</small>"
    if labels:
        classes.append("violation")
        mark += ' <span class="violation-mark" title="an assumption fails here">✗</span>'
        findings += [f'<span class="violation-label">{esc(label)} violated</span>' for label in labels]
    open_ = [p for p in pending if p["since_step"] <= k]
    if open_:
        classes.append("pending")
    for p in open_:
        if p["since_step"] == k:
            classes.append("pending-start")
            findings.append(f'<span class="pending-label">{esc(p["label"])} pending from here</span>')
    data = f' data-labels="{esc(" ".join(labels))}"' if labels else ""
    firings = [f["firings"]] if f.get("firings") else []
    return (f'<tr class="{" ".join(dict.fromkeys(classes))}" id="step-{k}" data-step="{k}"{data}><td>{mark}</td>'
            f"{step_cells(f, firings, control=False)}<td>{'<br>'.join(findings) or '–'}</td></tr>")


def _plots(shown: list, rows: dict, marks: dict, gap_starts: set, width: int = 480, height: int = 120) -> list[str]:
    names = list(dict.fromkeys(n for k in shown for n in list(rows[k]["env"]) + list(rows[k]["env_after"])))
    breaks = tuple(2 * i + 1 for i, k in enumerate(shown[:-1]) if k + 1 in gap_starts)
    marked = {2 * i + 0.5: f"step {k}: {', '.join(marks[k])} violated" for i, k in enumerate(shown) if k in marks}
    out = []
    for name in names:
        values = []
        for k in shown:
            values.append(number(rows[k]["env"].get(name, "")))
            values.append(number(rows[k]["env_after"].get(name, "")))
        if not values or any(v is None for v in values):
            continue
        labels = [("ε" if i % 2 == 0 else "ε′") + str(shown[i // 2]) for i in range(len(values))]
        out.append(plot_svg(name, values, labels, width, height, marked=marked, breaks=breaks, what="the shown steps"))
    return out
