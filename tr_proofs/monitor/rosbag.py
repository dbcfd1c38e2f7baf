"""ROS 1 and ROS 2 bags as logged runs, through the ``rosbags`` library (pure
Python, no ROS installation; ``pip install 'tr-proofs[monitor]'``).

A mapping file (TOML) names where each part of a step comes from::

    [percepts]                 # one step per message on this topic
    topic = "/percepts"
    field = "data"             # a string holding a QuLog list of percept facts
    after = 0.06               # optional: ε′ is read this many seconds after the percepts

    [actions]                  # optional: the action tuple, also a QuLog list
    topic = "/actions"
    field = "data"

    [env.rot_spd]              # one table per environment variable of the theory
    topic = "/odom"
    field = "twist.twist.angular.z"

Step i starts at the i-th message on the percepts topic (its time, counted
from the first such message, is the step's time).  ε_i is the last reading of
each variable at or before that message; ε′_i the last one at or before
``after`` seconds later (without ``after``: the last before the next step
starts, or at the end of the bag); the actions of step i are the last actions
message before the next step (none: not logged for that step).  Messages are
read in time order, one at a time.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterator, Sequence

from ..diagnostics import Diagnostic, InputError, Source, Span
from .log import RawStep


def _located_in(source: Source, needle: str, message: str, hint=None) -> InputError:
    at = source.text.find(needle) if needle else -1
    if at < 0:
        return InputError(Diagnostic("error", message, Span(source, 1, 1, 1, 2), hint))
    line = source.text.count("\n", 0, at) + 1
    column = at - (source.text.rfind("\n", 0, at) + 1) + 1
    return InputError(Diagnostic("error", message, Span(source, line, column, line, column + len(needle)), hint))


def _load_toml(path: str) -> tuple[dict, Source]:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    import re

    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise InputError(Diagnostic("error", f"cannot read the mapping file {path}: {exc.strerror or exc}")) from None
    source = Source(path, text)
    try:
        return tomllib.loads(text), source
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"at line (\d+), column (\d+)", str(exc))
        line, column = (int(m.group(1)), int(m.group(2))) if m else (1, 1)
        raise InputError(Diagnostic("error", f"the mapping file is not TOML: {str(exc).split(' (at line')[0]}",
                                    Span(source, line, column, line, column + 1))) from None


class Mapping:
    """Where the percepts, the actions and each environment variable are."""

    def __init__(self, path: str, env_names: Sequence[str]):
        data, source = _load_toml(path)
        self.source = source
        percepts = data.get("percepts")
        self.after = percepts.pop("after", None) if isinstance(percepts, dict) else None
        if self.after is not None and (type(self.after) not in (int, float) or self.after < 0):
            raise _located_in(source, "after", "`after` is not a number of seconds", "after = 0.05")
        self.percepts = self._entry(percepts, "percepts")
        if self.percepts is None:
            raise _located_in(source, "", "the mapping has no [percepts] table", "[percepts] names the topic and field of the percept facts")
        self.actions = self._entry(data.get("actions"), "actions")
        env = data.get("env", {})
        if not isinstance(env, dict):
            raise _located_in(source, "env", "`env` is not a table", "write one [env.NAME] table per variable")
        for name in env:
            if name not in env_names:
                raise _located_in(source, f"[env.{name}]", f"{name} is not an environment variable of the theory",
                                  "the theory's are " + ", ".join(env_names))
        self.env = []
        for name in env_names:
            entry = self._entry(env.get(name), f"env.{name}")
            if entry is None:
                raise _located_in(source, "", f"the mapping does not say where {name} is read", f"add an [env.{name}] table with topic and field")
            self.env.append(entry)
        for unknown in set(data) - {"percepts", "actions", "env"}:
            raise _located_in(source, unknown, f"unknown table `{unknown}`", "the tables are [percepts], [actions] and [env.NAME]")

    def _entry(self, table, what: str):
        if table is None:
            return None
        if not isinstance(table, dict) or not isinstance(table.get("topic"), str) or not isinstance(table.get("field"), str):
            raise _located_in(self.source, f"[{what}]", f"[{what}] needs a topic and a field, both strings",
                              'topic = "/odom"  field = "twist.twist.angular.z"')
        extra = set(table) - {"topic", "field"}
        if extra:
            key = sorted(extra)[0]
            raise _located_in(self.source, key, f"unknown key `{key}` in [{what}]", "the keys are topic and field")
        return table["topic"], tuple(table["field"].split(".")), what


class BagLog:
    """The steps of a bag, by a mapping."""

    def __init__(self, path: str, env_names: Sequence[str], mapping_path: str):
        self.path = path
        self.env_names = tuple(env_names)
        self.mapping = Mapping(mapping_path, env_names)

    def __iter__(self) -> Iterator[RawStep]:
        try:  # the optional dependency, loaded only for a bag
            from rosbags.highlevel import AnyReader
            from rosbags.typesys import Stores, get_typestore
        except ModuleNotFoundError:
            raise InputError(Diagnostic("error", f"reading the bag {self.path} needs the rosbags library, which is not installed",
                                        None, "pip install 'tr-proofs[monitor]'")) from None

        m = self.mapping
        paths = [Path(self.path)]
        if not os.path.exists(self.path):
            raise InputError(Diagnostic("error", f"cannot read {self.path}: no such file or directory"))
        try:
            reader = AnyReader(paths, default_typestore=get_typestore(Stores.ROS2_HUMBLE))
            reader.open()
        except Exception as exc:  # rosbags' errors for a file that is not a bag
            raise InputError(Diagnostic("error", f"{self.path} is not a ROS bag that rosbags can read: {exc}")) from None
        try:
            topics = {c.topic for c in reader.connections}
            for topic, field, what in [m.percepts] + ([m.actions] if m.actions else []) + m.env:
                if topic not in topics:
                    raise _located_in(m.source, f'"{topic}"', f"the bag has no topic {topic} (for {what})",
                                      "its topics are " + ", ".join(sorted(topics)))
            yield from self._steps(reader)
        finally:
            reader.close()

    def _steps(self, reader) -> Iterator[RawStep]:
        m = self.mapping
        env_by_topic: dict[str, list] = {}
        for k, (topic, field, what) in enumerate(m.env):
            env_by_topic.setdefault(topic, []).append((k, field, what))
        latest: list = [None] * len(m.env)
        wanted = {m.percepts[0], *(t for t, _, _ in m.env)} | ({m.actions[0]} if m.actions else set())
        connections = [c for c in reader.connections if c.topic in wanted]
        pending = None  # the step whose ε′ is still being read
        step_ns = 0
        first_ns = None
        number = 0
        after_ns = None if m.after is None else round(m.after * 1e9)
        post = None  # ε′ of the pending step, once its time has passed
        for conn, stamp, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, conn.msgtype)
            topic = conn.topic
            if pending is not None and post is None and after_ns is not None and stamp > step_ns + after_ns:
                post = self._readings(latest, pending)
            if topic in env_by_topic:
                for k, field, what in env_by_topic[topic]:
                    latest[k] = self._field(msg, field, what, topic, stamp)
            if m.actions and topic == m.actions[0] and pending is not None:
                pending.actions = self._text(msg, m.actions[1], "actions", topic, stamp)
            if topic == m.percepts[0]:
                if pending is not None:
                    pending.post = post if post is not None else self._readings(latest, pending)
                    pending.key = _key(pending)
                    yield pending
                post, step_ns = None, stamp
                if first_ns is None:
                    first_ns = stamp
                number += 1
                time = (stamp - first_ns) / 1e9
                text = self._text(msg, m.percepts[1], "percepts", topic, stamp)
                pending = RawStep(number, number, f"{topic} at {time:.9g} s: {text}", time, text, None, None, None)
                pending.env = self._readings(latest, pending)
        if pending is not None:
            pending.post = post if post is not None else self._readings(latest, pending)
            pending.key = _key(pending)
            yield pending

    def _readings(self, latest: list, step: RawStep) -> tuple:
        for k, value in enumerate(latest):
            if value is None:
                topic, field, what = self.mapping.env[k]
                raise step.error(self.path, f"no reading of {what[4:]} on {topic} yet at step {step.number} (t = {step.time:.9g} s)")
        return tuple(latest)

    def _field(self, msg, field: tuple, what: str, topic: str, stamp: int):
        value = msg
        for part in field:
            if not hasattr(value, part):
                raise _located_in(self.mapping.source, ".".join(field), f"the messages on {topic} have no field {'.'.join(field)} (for {what})",
                                  f"{type(msg).__name__} has " + ", ".join(sorted(a for a in dir(msg) if not a.startswith("_"))))
            value = getattr(value, part)
        if hasattr(value, "item") and not isinstance(value, (bool, int, float, str)):
            value = value.item()  # a numpy scalar
        if not isinstance(value, (bool, int, float, str)):
            raise _located_in(self.mapping.source, ".".join(field), f"{topic} field {'.'.join(field)} is a {type(value).__name__}, not a bool, number or string")
        return value

    def _text(self, msg, field: tuple, what: str, topic: str, stamp: int) -> str:
        value = self._field(msg, field, what, topic, stamp)
        if not isinstance(value, str):
            raise _located_in(self.mapping.source, ".".join(field), f"the {what} field {'.'.join(field)} on {topic} is not a string",
                              "it holds a QuLog list, like [see(bottle, near, centre)]")
        return value


def _key(step: RawStep) -> tuple:
    # a bag's true is 1 to Python: the types are part of the key
    return (step.percepts, step.actions, step.env, tuple(map(type, step.env)), step.post, tuple(map(type, step.post)))
