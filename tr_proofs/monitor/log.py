"""Logged runs, read a step at a time: JSON Lines and CSV (ROS bags are in
:mod:`.rosbag`).

A step of a log is the raw material of one TeleoR state (ε, β, ε′): the time,
the percept facts the robot perceived, optionally the action tuple it did, and
the environment readings before (ε) and after (ε′) the step.  Readers give
:class:`RawStep` objects whose fields are still text and JSON values; the
monitor decodes them (:mod:`.decode`), with caches, because a long log repeats
the same percept batches and readings many times.

JSON Lines, one record per line::

    {"time": 0.0, "percepts": ["see(bottle, far, right)"], "actions": ["move(4.5)", "turn(right, 0.5)"],
     "env": {"rot_spd": 0, "fwd_spd": 0, "bot_in_front": false},
     "env_after": {"rot_spd": 0.5, "fwd_spd": 4.5, "bot_in_front": false}}

CSV, a header row naming the columns ``time``, ``percepts``, optionally
``actions``, then every environment variable twice: ``rot_spd`` (read in ε)
and ``rot_spd'`` (read in ε′, as formulas write it); a percept or action cell
is a QuLog list, ``[see(bottle, near, centre)]``.

Readers never hold more than one line.  Bad input is an
:class:`~tr_proofs.diagnostics.InputError` at FILE:LINE:COL.
"""

from __future__ import annotations

import csv
import json
import math
import re
from dataclasses import dataclass
from typing import Iterator, Optional, Sequence

from ..diagnostics import Diagnostic, InputError, Source, Span


@dataclass(frozen=True, eq=False)
class LogLine(Source):
    """One line of a log as a diagnostic's source: only that line is kept."""

    number: int = 0
    content: str = ""

    def line(self, number: int) -> str:
        return self.content if number == self.number else ""


def located(path: str, number: int, content: str, column: int, message: str, hint: Optional[str] = None,
            width: int = 1) -> InputError:
    """An :class:`InputError` at ``path:number:column`` showing ``content``."""
    source = LogLine(path, "", number, content)
    span = Span(source, number, max(column, 1), number, max(column, 1) + max(width, 1))
    return InputError(Diagnostic("error", message, span, hint))


class RawStep:
    """One step as a reader found it.  ``percepts`` and ``actions`` are the
    reader's keys for the decoder (a tuple of fact texts, or one QuLog list
    text); ``actions`` None when the log does not say; ``env`` and ``post``
    the readings of the theory's environment variables, in the theory's
    order, as JSON values or text; ``key`` a hashable value that two steps
    share only when these four are the same."""

    __slots__ = ("number", "line", "text", "time", "percepts", "actions", "env", "post", "key")

    def __init__(self, number, line, text, time, percepts, actions, env, post, key=None):
        self.number = number
        self.line = line
        self.text = text
        self.time = time
        self.percepts = percepts
        self.actions = actions
        self.env = env
        self.post = post
        self.key = key  # equal keys: equal percepts, actions and readings

    def error(self, path: str, message: str, near: Optional[str] = None, hint: Optional[str] = None) -> InputError:
        """A located error on this step's line, at the first place ``near``
        occurs in it (the start of the line otherwise)."""
        column = 1
        width = 1
        text = self.text.rstrip("\r\n")
        if near:
            at = text.find(near)
            if at >= 0:
                column, width = at + 1, len(near)
        return located(path, self.line, text, column, message, hint, width)


#: a JSON number, exactly (``float`` also takes ``nan``, ``inf`` and ``1_0``)
_JSON_NUMBER = re.compile(r"-?(?:0|[1-9][0-9]*)(?:\.[0-9]+)?(?:[eE][-+]?[0-9]+)?")

#: how many distinct records the JSON Lines reader keeps decoded
CACHE_ENTRIES = 50_000


def _is_number(v) -> bool:
    return type(v) in (int, float)


class JsonLinesLog:
    """``path`` as JSON Lines, one record per step (see the module docstring)."""

    FIELDS = ("time", "percepts", "actions", "env", "env_after")

    def __init__(self, path: str, env_names: Sequence[str]):
        self.path = path
        self.env_names = tuple(env_names)

    def __iter__(self) -> Iterator[RawStep]:
        """The steps.  A record that repeats an earlier one but for its time
        (robot logs hold long runs of them) is not parsed again: the text
        after ``{"time": NUMBER,`` is the key of a bounded cache of the
        decoded fields, and it is used only when that number is the record's
        one ``time`` (checked when the record was first parsed)."""
        path = self.path
        cache: dict = {}
        serial = 0
        last_time = None
        number = 0
        number_re = _JSON_NUMBER
        with _open(path) as fh:
            for line_no, text in enumerate(fh, start=1):
                number += 1
                comma = text.find(",", 9)
                if text.startswith('{"time": ') and comma > 0:
                    hit = cache.get(text[comma:])
                    if hit is not None and number_re.fullmatch(text, 9, comma):
                        time = float(text[9:comma])
                        if last_time is not None and time < last_time:
                            step = RawStep(number, line_no, text.rstrip("\n"), time, *hit)
                            raise step.error(path, f"time goes backwards: {text[9:comma]} after {last_time}", text[9:comma])
                        last_time = time
                        yield RawStep(number, line_no, text, time, *hit)
                        continue
                if not text.strip():
                    number -= 1
                    continue
                step = self._parse(text.rstrip("\n"), number, line_no)
                if last_time is not None and step.time < last_time:
                    raise step.error(path, f"time goes backwards: {step.time} after {last_time}", '"time"')
                last_time = step.time
                if text.startswith('{"time": ') and comma > 0 and number_re.fullmatch(text, 9, comma) \
                        and float(text[9:comma]) == step.time:
                    serial += 1
                    if len(cache) >= CACHE_ENTRIES:
                        cache.clear()
                    step.key = serial
                    cache[text[comma:]] = (step.percepts, step.actions, step.env, step.post, serial)
                yield step

    def _parse(self, text: str, number: int, line_no: int) -> RawStep:
        path, names = self.path, self.env_names
        try:
            rec = json.loads(text)
        except json.JSONDecodeError as exc:
            raise located(path, line_no, text, exc.colno, f"not a JSON record: {exc.msg}",
                          "one JSON object per line: time, percepts, actions (optional), env, env_after") from None
        if type(rec) is not dict:
            raise located(path, line_no, text, 1, "a log record is a JSON object", "{\"time\": 0.0, \"percepts\": [...], \"env\": {...}, \"env_after\": {...}}")
        step = RawStep(number, line_no, text, None, None, None, None, None)
        time = rec.get("time")
        if not _is_number(time) or not math.isfinite(time):
            raise step.error(path, "the record has no number `time` (seconds)" if time is None else "`time` is not a finite number", '"time"')
        step.time = time
        percepts = rec.get("percepts")
        if type(percepts) is not list or not all(type(p) is str for p in percepts):
            raise step.error(path, "`percepts` is not a list of percept facts written as strings" if percepts is not None
                             else "the record has no `percepts`", '"percepts"', 'write ["see(bottle, near, centre)"], or [] for none')
        step.percepts = tuple(percepts)
        actions = rec.get("actions")
        if actions is not None:
            if type(actions) is not list or not all(type(a) is str for a in actions):
                raise step.error(path, "`actions` is not a list of actions written as strings", '"actions"',
                                 'write ["turn(right, 0.5)"], [] for none, or leave it out')
            step.actions = tuple(actions)
        extra = [k for k in rec if k not in self.FIELDS]
        if extra:
            raise step.error(path, f"unknown field `{extra[0]}`", f'"{extra[0]}"', "the fields are " + ", ".join(self.FIELDS))
        name_set = set(names)
        step.env = self._readings(rec, "env", step, names, name_set)
        step.post = self._readings(rec, "env_after", step, names, name_set)
        # JSON's true is 1 to Python: the types are part of the key
        step.key = (step.percepts, step.actions, step.env, tuple(map(type, step.env)), step.post, tuple(map(type, step.post)))
        return step

    def _readings(self, rec: dict, key: str, step: RawStep, names, name_set) -> tuple:
        table = rec.get(key)
        if not names and table is None:
            return ()
        if type(table) is not dict:
            raise step.error(self.path, f"the record has no `{key}` object" if table is None else f"`{key}` is not an object",
                             f'"{key}"' if table is not None else None,
                             f"give the readings of {', '.join(names)} " + ("before the step" if key == "env" else "after it"))
        if len(table) != len(names) or not name_set.issuperset(table):
            missing = [n for n in names if n not in table]
            extra = [n for n in table if n not in name_set]
            if extra:
                raise step.error(self.path, f"`{extra[0]}` in `{key}` is not an environment variable of the theory", f'"{extra[0]}"',
                                 "the theory's are " + ", ".join(names))
            raise step.error(self.path, f"`{key}` has no reading of {', '.join(missing)}", f'"{key}"')
        return tuple([table[n] for n in names])


class CsvLog:
    """``path`` as CSV (see the module docstring)."""

    def __init__(self, path: str, env_names: Sequence[str]):
        self.path = path
        self.env_names = tuple(env_names)

    def __iter__(self) -> Iterator[RawStep]:
        path = self.path
        with _open(path) as fh:
            lines = _numbered(fh)
            try:
                line_no, header_text = next(lines)
            except StopIteration:
                return
            header = next(csv.reader([header_text]))
            columns = {name.strip(): k for k, name in enumerate(header)}
            for needed in ("time", "percepts"):
                if needed not in columns:
                    raise located(path, line_no, header_text, 1, f"the header has no `{needed}` column",
                                  "columns: time, percepts, actions (optional), each environment variable and its primed form")
            env_cols, post_cols = [], []
            for name in self.env_names:
                for cols, col in ((env_cols, name), (post_cols, name + "'")):
                    if col not in columns:
                        raise located(path, line_no, header_text, 1, f"the header has no `{col}` column",
                                      f"`{name}` is read in ε (before the step), `{name}'` in ε′ (after it)")
                    cols.append(columns[col])
            known = {"time", "percepts", "actions"} | set(self.env_names) | {n + "'" for n in self.env_names}
            for name in columns:
                if name not in known:
                    raise located(path, line_no, header_text, max(header_text.find(name), 0) + 1,
                                  f"`{name}` is not an environment variable of the theory", "the theory's are " + ", ".join(self.env_names),
                                  len(name))
            t_col, p_col, a_col = columns["time"], columns["percepts"], columns.get("actions")
            width = len(header)
            last_time = None
            number = 0
            for line_no, text in lines:
                if not text.strip():
                    continue
                row = next(csv.reader([text]))
                number += 1
                step = RawStep(number, line_no, text, None, None, None, None, None)
                if len(row) != width:
                    raise step.error(path, f"{len(row)} cells where the header has {width}")
                try:
                    time = float(row[t_col])
                except ValueError:
                    time = math.nan
                if not math.isfinite(time):
                    raise step.error(path, f"time {row[t_col]!r} is not a finite number", row[t_col] or None)
                if last_time is not None and time < last_time:
                    raise step.error(path, f"time goes backwards: {row[t_col]} after {last_time}", row[t_col])
                last_time = time
                step.time = time
                step.percepts = row[p_col]
                if a_col is not None and row[a_col].strip():
                    step.actions = row[a_col]
                step.env = tuple([row[k] for k in env_cols])
                step.post = tuple([row[k] for k in post_cols])
                step.key = (step.percepts, step.actions, step.env, step.post)
                yield step


def _numbered(fh):
    for number, text in enumerate(fh, start=1):
        yield number, text.rstrip("\r\n")


def _open(path: str):
    try:
        return open(path, encoding="utf-8", newline="")
    except OSError as exc:
        raise InputError(Diagnostic("error", f"cannot read {path}: {exc.strerror or exc}")) from None
