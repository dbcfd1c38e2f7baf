"""From a log's text and JSON values to the terms of a TeleoR state.

A percept fact is parsed as a QuLog term and checked against the program's
percept declarations (:func:`~tr_proofs.runtime.store.check_percept_fact`);
an action as a term; an environment reading against its variable's type:
``bool`` takes ``true``/``false``, ``num`` a number, ``int`` an integer, an
enumeration one of its atoms.  A JSON number becomes the exact decimal it is
written as (``0.45`` is 9/20, not the nearest binary fraction), as the
theory's own numbers are.

Each distinct percept batch, action tuple and row of readings is decoded once
and kept in a bounded cache (:class:`BoundedCache`): a long log repeats them,
and memory stays constant however long the log is.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Optional

from ..diagnostics import InputError, Source
from ..lang import ast as A
from ..lang.printer import print_term
from ..runtime.store import check_percept_fact
from ..runtime.terms import is_ground
from ..runtime.types import value_has_type
from .log import RawStep, located

#: how many entries a cache keeps before it starts afresh
CACHE_LIMIT = 50_000

TRUE, FALSE = A.Atom("true"), A.Atom("false")


class BoundedCache(dict):
    """A dict that empties itself when it reaches ``limit`` entries: constant
    memory, and after a reset the entries are simply computed again."""

    def __init__(self, limit: int = CACHE_LIMIT):
        super().__init__()
        self.limit = limit

    def put(self, key, value):
        if len(self) >= self.limit:
            self.clear()
        self[key] = value
        return value


class Decoder:
    """Decodes the raw steps of one log for one theory."""

    def __init__(self, theory, path: str):
        self.theory = theory
        self.program = theory.program
        self.path = path
        self.env_names = tuple(theory.env)
        self.types = tuple(theory.env[n].type for n in self.env_names)
        self.percept_cache = BoundedCache()
        self.action_cache = BoundedCache()
        self.env_cache = BoundedCache()

    # ---------------------------------------------------------- percepts
    def percepts(self, step: RawStep) -> tuple[A.Term, ...]:
        raw = step.percepts
        facts = self.percept_cache.get(raw)
        if facts is None:
            facts = self.percept_cache.put(raw, self._facts(step, raw, "percept"))
        return facts

    def actions(self, step: RawStep) -> Optional[tuple[A.Term, ...]]:
        raw = step.actions
        if raw is None:
            return None
        acts = self.action_cache.get(raw)
        if acts is None:
            acts = self.action_cache.put(raw, self._facts(step, raw, "action"))
        return acts

    def _facts(self, step: RawStep, raw, what: str) -> tuple[A.Term, ...]:
        if isinstance(raw, str):  # one QuLog list (CSV, bags)
            term = self._parse(step, raw, what + " list")
            if not isinstance(term, A.ListTerm) or term.tail is not None:
                raise step.error(self.path, f"the {what}s are not a QuLog list", raw or None,
                                 f"write them like [{'see(bottle, near, centre)' if what == 'percept' else 'turn(right, 0.5)'}], or [] for none")
            items = term.items
        else:
            items = tuple(self._parse(step, text, what) for text in raw)
        out = []
        for term in items:
            if what == "percept":
                fact, problem = check_percept_fact(self.program, term)
                if problem is not None:
                    raise step.error(self.path, problem.message, print_term(term) if not isinstance(raw, tuple) else None, problem.hint)
                out.append(fact)
            else:
                if isinstance(term, A.Atom):
                    term = A.Compound(term.name, (), span=term.span)
                if not isinstance(term, A.Compound) or not is_ground(term):
                    raise step.error(self.path, f"{print_term(term)} is not a ground action", None)
                out.append(term)
        return tuple(out)

    def _parse(self, step: RawStep, text: str, what: str) -> A.Term:
        try:
            from ..syntax.parser import parse_source

            return parse_source(Source(self.path, text), "term_top")
        except InputError as exc:
            d = exc.diagnostics[0]
            at = step.text.find(text)
            inner = d.span.column if d.span is not None and d.span.line == 1 else 1
            column = (at + inner) if at >= 0 else 1
            raise located(self.path, step.line, step.text, column, f"this {what} does not parse: {d.message}", d.hint) from None

    # ------------------------------------------------------- environment
    def env(self, step: RawStep, after: bool) -> dict:
        raw = step.post if after else step.env
        # the types are part of the key: JSON's true is 1 to Python
        key = (raw, tuple(map(type, raw)))
        table = self.env_cache.get(key)
        if table is None:
            table = self.env_cache.put(key, {name: self._value(step, name, t, v, after)
                                             for name, t, v in zip(self.env_names, self.types, raw)})
        return table

    def _value(self, step: RawStep, name: str, t, v, after: bool) -> A.Term:
        tname = t.name if isinstance(t, A.TypeName) else None
        where = f"{name}{chr(39) if after else ''}"
        if isinstance(v, str):  # CSV and bag text
            v = v.strip()
            if tname == "bool":
                if v in ("true", "false"):
                    return TRUE if v == "true" else FALSE
            elif tname in ("num", "int", "nat"):
                try:
                    value = Fraction(v)
                except (ValueError, ZeroDivisionError):
                    value = None
                if value is not None and (tname == "num" or value.denominator == 1) and (tname != "nat" or value >= 0):
                    return A.Num(value, tname != "num", v)
            else:
                term = A.Atom(v)
                if v and value_has_type(self.program, term, t) is None:
                    return term
            raise step.error(self.path, f"{where} = {v!r} is not a value of its type {_type_text(t)}", v or None)
        if tname == "bool":
            if type(v) is bool:
                return TRUE if v else FALSE
        elif tname in ("num", "int", "nat"):
            if type(v) is int and (tname != "nat" or v >= 0):
                return A.Num.of(v, tname != "num")
            if type(v) is float and tname == "num" and v == v and v not in (float("inf"), float("-inf")):
                return A.Num.of(v)
        elif type(v) is str:
            pass
        raise step.error(self.path, f"{where} = {_json_text(v)} is not a value of its type {_type_text(t)}", f'"{name}"')


def _type_text(t) -> str:
    return t.name if isinstance(t, A.TypeName) else str(t)


def _json_text(v) -> str:
    import json

    return json.dumps(v)
