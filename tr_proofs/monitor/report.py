"""The monitor's report: a table per assumption, then the findings."""

from __future__ import annotations

from .check import MonitorResult


def format_report(result: MonitorResult) -> str:
    lines = [f"{result.log}: {result.steps} step{'s' if result.steps != 1 else ''} over {result.duration:.6g} s, "
             f"task {result.task}   ({result.theory})", ""]
    conf = result.conformance
    rows = [("assumption", "kind", "status", "checked", "violations", "first violation")]
    conf_status = "violated" if (conf.differences or conf.stuck) else ("holds" if conf.checked else "no actions logged")
    rows.append(("(actions)", "conformance", conf_status, str(conf.checked), str(conf.differences + conf.stuck),
                 _where(conf.first)))
    for a in result.assumptions:
        rows.append((a.label, a.kind, a.status, str(a.checked), str(a.violations), _where(a.first)))
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    for k, row in enumerate(rows):
        lines.append("  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip())
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    if conf.first is not None:
        f = conf.first
        lines += ["", f"(actions) at step {f['step']} (time {f['time']:g} s, line {f['line']}): {f.get('message', '')}"]
        if "logged_actions" in f:
            lines.append(f"    logged:  {_tuple(f['logged_actions'])}, which {_rule(f['logged_rule'])}")
        lines.append(f"    program: {_tuple(f['actions'])}, by {f['firings'] or 'no rule'}")
        lines.append(f"    percepts: {_tuple(f['percepts'], '[]')}")
    for a in result.assumptions:
        if a.first is not None:
            f = a.first
            lines += ["", f"{a.label} {a.kind}: {a.formula}",
                      f"    first violated at step {f['step']} (time {f['time']:g} s, line {f['line']})"
                      + (f", in {f['position']}" if "position" in f else "")
                      + (f", for the obligation open since step {f['since_step']} (time {f['since_time']:g} s)"
                         if "since_step" in f and f["since_step"] != f["step"] else "")]
            lines.append(f"    ε:  {_values(f['env'])}")
            lines.append(f"    ε′: {_values(f['env_after'])}")
            lines.append(f"    percepts: {_tuple(f['percepts'], '[]')}; actions: {_tuple(f['actions'])} ({f['firings']})")
            if "next_step" in f:
                g = f["next_step"]
                lines.append(f"    next step {g['step']} (time {g['time']:g} s): ε: {_values(g['env'])}")
        for p in a.pending:
            lines += ["", f"{a.label} {a.kind}: {a.formula}",
                      f"    pending at the end of the log: open since step {p['since_step']} (time {p['since_time']:g} s), "
                      f"for {p['seconds']:.6g} s, and none of {', '.join(p['awaiting'])} has come yet",
                      f"    still to come: {p['open']}"]
    lines += ["", "holds: no violation in the log" + (" (eventualities still pending)" if any(a.pending for a in result.assumptions) else "")
              if not result.violated else "violated: the log breaks an assumption or the program"]
    return "\n".join(lines)


def _where(f) -> str:
    return "-" if f is None else f"step {f['step']}, t = {f['time']:g} s"


def _values(table: dict) -> str:
    return ", ".join(f"{k} = {v}" for k, v in table.items())


def _tuple(items, empty="()") -> str:
    return ", ".join(items) if items else empty


def _rule(rule) -> str:
    return "no rule of the program gives" if rule is None else f"rule {rule} gives"
