"""How the percept facts of a symbolic belief store are represented.

A percept whose argument types are all finite (enumerations, ranges, bool) is
represented exactly: one Z3 Boolean per ground instance, ``see[bottle,near,left]@3``.
The instances are those over the named values of each type; an open
enumeration's anonymous values are added only where some query leaves that
argument open (a variable that nothing binds to a named value), and then the
representation is *bounded* (it has room for ``extra_open`` unnamed values only).

A percept with a ``num`` or ``int`` argument is represented by ``slots`` fact
slots per state, each a presence Boolean and Z3 argument variables: a belief
store with more such facts than slots is not represented, so an encoding that
uses slots is bounded and its proofs are reported unknown with the bound named.
"""

from __future__ import annotations

import itertools
import math
from typing import Optional

import z3

from ..diagnostics import UnsupportedError
from ..lang import ast as A
from ..lang.classcode import dataclass
from ..program.model import Program
from ..lang.printer import print_term, print_type
from ..runtime.terms import term_key
from .sorts import Sorts
from ..solver import true_in
from .symbolic import FALSE, TRUE, PerceptSource, SVal, ZVal, conj, terms_equal

# the most instances (facts of one symbolic state) a percept with finite
# argument types may have
MAX_PERCEPT_INSTANCES = 10_000


@dataclass
class PerceptLayout:
    name: str
    types: tuple[str, ...]
    mode: str  # "instances" | "slots"
    instances: tuple[tuple[A.Term, ...], ...] = ()
    slots: int = 0


class PerceptTable:
    """The layout of every percept, decided once per encoding."""

    def __init__(self, program: Program, sorts: Sorts, *, slots: int = 2, formulas=()):
        from .intervals import numeric_regions

        self.program = program
        self.sorts = sorts
        self.default_slots = slots
        self.layouts: dict[str, PerceptLayout] = {}
        self.open_positions: set[tuple[str, int]] = set()  # filled by surveys
        self.approximations: list[str] = []
        self.slot_notes: dict[str, str] = {}  # percept -> its fact-slot bound, as a note
        self._positions: dict[str, dict] = {}  # percept -> instance key -> place in its layout
        # numeric arguments only ever compared with constants: exact representatives
        self.regions = numeric_regions(program, formulas)
        for name, info in program.percepts.items():
            types = tuple(_param_type_name(p) for p in info.sig.params)
            self.layouts[name] = self._layout(name, types)

    def _layout(self, name: str, types: tuple[str, ...]) -> PerceptLayout:
        infos = []
        for t in types:
            try:
                infos.append(self.sorts.info(t))
            except UnsupportedError:
                infos.append(None)
        if all((i is not None and i.finite) or (name, k) in self.regions for k, i in enumerate(infos)):
            return PerceptLayout(name, types, "instances")
        return PerceptLayout(name, types, "slots", slots=self.default_slots)

    def finalise(self) -> None:
        """Fix the instance sets after the surveys recorded which open-enumeration
        positions some query leaves open."""
        for layout in self.layouts.values():
            if layout.mode == "instances":
                domains = []
                for pos, t in enumerate(layout.types):
                    if (layout.name, pos) in self.regions:
                        domains.append(self.regions[(layout.name, pos)])
                        continue
                    info = self.sorts.info(t)
                    if info.open and (layout.name, pos) in self.open_positions:
                        domains.append(info.values)
                        note = f"open enumeration {t} in {layout.name}/{len(layout.types)} represented with {len(info.values) - info.named} unnamed values"
                        if note not in self.approximations:
                            self.approximations.append(note)
                    else:
                        domains.append(info.values[: info.named])
                count = math.prod(len(d) for d in domains)
                if count > MAX_PERCEPT_INSTANCES:
                    # one Boolean per instance and state: past this the encoding
                    # takes gigabytes (a 100,000-value enumeration did)
                    info = self.program.percepts.get(layout.name)
                    raise UnsupportedError(f"the percept {layout.name}/{len(layout.types)} with {count:,} instances "
                                           f"(more than {MAX_PERCEPT_INSTANCES:,})", info.sig.span if info else None,
                                           "each instance is a fact of every symbolic state")
                layout.instances = tuple(itertools.product(*domains))
            else:
                note = f"percept {layout.name}/{len(layout.types)} has a num or int argument and is represented with {layout.slots} fact slots per state"
                self.slot_notes[layout.name] = note
                if note not in self.approximations:
                    self.approximations.append(note)

    def position(self, name: str, inst: tuple) -> Optional[int]:
        """The place of instance ``inst`` in the layout of ``name``."""
        index = self._positions.get(name)
        if index is None:
            index = self._positions[name] = {tuple(term_key(v) for v in i): k for k, i in enumerate(self.layouts[name].instances)}
        return index.get(tuple(term_key(v) for v in inst))

    def all_values(self, name: str, args: tuple[Optional[SVal], ...], span) -> list[tuple[SVal, ...]]:
        """For surveys: every fact of ``name`` agreeing with the bound args."""
        layout = self.layouts[name]
        out = []
        if layout.mode == "instances":
            for pos, (a, t) in enumerate(zip(args, layout.types)):
                if (name, pos) in self.regions:
                    continue
                info = self.sorts.info(t)
                if info.open and (a is None or isinstance(a, ZVal)):
                    self.open_positions.add((name, pos))
            domains = []
            for pos, (a, t) in enumerate(zip(args, layout.types)):
                if (name, pos) in self.regions:
                    values = self.regions[(name, pos)]
                    if a is not None and not isinstance(a, ZVal):
                        values = tuple(v for v in values if terms_equal(v, a))
                    domains.append(values)
                    continue
                info = self.sorts.info(t)
                values = info.values[: info.named] if not info.open or a is not None else info.values
                if a is not None and not isinstance(a, ZVal):
                    self.sorts.require_value(a, t, span)
                    values = tuple(v for v in info.values if terms_equal(v, a))
                domains.append(values)
            for combo in itertools.product(*domains):
                out.append(tuple(combo))
            return out
        # slots: one symbolic representative
        vals = []
        for pos, (a, t) in enumerate(zip(args, layout.types)):
            if a is not None:
                vals.append(a)
            else:
                info = self.sorts.info(t)
                vals.append(ZVal(z3.Const(f"survey:{name}:{pos}", info.sort), info.name))
        return [tuple(vals)]


def _param_type_name(p: A.Param) -> str:
    t = p.base_type
    if isinstance(t, A.TypeName) and not t.args:
        return t.name
    return print_type(t) if t is not None else "term"


class StatePercepts(PerceptSource):
    """The percept facts of symbolic state ``index``."""

    def __init__(self, table: PerceptTable, index: int):
        self.table = table
        self.index = index
        self.present: dict[tuple[str, tuple[A.Term, ...]], z3.BoolRef] = {}
        self.slots: dict[str, list[tuple[z3.BoolRef, tuple[ZVal, ...]]]] = {}
        self.side_constraints: list[z3.BoolRef] = []
        for name, layout in table.layouts.items():
            if layout.mode == "instances":
                for inst in layout.instances:
                    label = f"{name}({', '.join(print_term(v) for v in inst)})@{index}" if inst else f"{name}()@{index}"
                    self.present[(name, inst)] = z3.Bool(label)
            else:
                rows = []
                for s in range(layout.slots):
                    flag = z3.Bool(f"{name}#slot{s}@{index}")
                    vals = []
                    for pos, t in enumerate(layout.types):
                        info = table.sorts.info(t)
                        v = z3.Const(f"{name}#slot{s}.{pos}@{index}", info.sort)
                        rc = table.sorts.range_constraint(v, t)
                        if rc is not None:
                            self.side_constraints.append(rc)
                        vals.append(ZVal(v, info.name))
                    rows.append((flag, tuple(vals)))
                self.slots[name] = rows
        self.ranks: dict[tuple[str, int], z3.ArithRef] = {}  # made on first use (encode/fact_order.py)
        self.rank_of = None  # a view's: (name, position) -> its chain of the states' ranks

    def arrival(self, name: str, fact_vals: tuple) -> Optional[tuple[z3.ArithRef, int]]:
        """The arrival rank and the layout position of the fact ``fact_vals``
        of ``name`` (the values a query of this store returned), or None if it
        is not one of this store's facts.  The facts of one percept arrive in
        the order of (rank, position): see encode/fact_order.py."""
        layout = self.table.layouts.get(name)
        if layout is None:
            return None
        if layout.mode == "instances":
            pos = self.table.position(name, tuple(fact_vals))
        else:
            pos = next((k for k, (_, vals) in enumerate(self.slots.get(name, ())) if vals is fact_vals or
                        (len(vals) == len(fact_vals) and all(a is b for a, b in zip(vals, fact_vals)))), None)
        return None if pos is None else (self.rank(name, pos), pos)

    def rank(self, name: str, pos: int) -> z3.ArithRef:
        """The arrival rank of fact ``pos`` of ``name`` (an unconstrained integer)."""
        if self.rank_of is not None:
            return self.rank_of(name, pos)
        r = self.ranks.get((name, pos))
        if r is None:
            r = self.ranks[(name, pos)] = z3.Int(f"{name}#rank{pos}@{self.index}")
        return r

    def view(self, present: dict, slots: dict, rank_of=None) -> "StatePercepts":
        """The same layout over other Z3 terms (the loop-target view of
        :class:`~tr_proofs.encode.state.LoopTarget`): queries and decoding
        work on it as on a state's own facts."""
        out = object.__new__(StatePercepts)
        out.table = self.table
        out.index = -1
        out.present = present
        out.slots = slots
        out.side_constraints = []
        out.ranks = {}
        out.rank_of = rank_of
        return out

    def query(self, name, args, span):
        layout = self.table.layouts.get(name)
        if layout is None:
            raise UnsupportedError(f"the percept {name}", span)
        out = []
        if layout.mode == "instances":
            for inst in layout.instances:
                c = TRUE
                ok = True
                for a, v, t in zip(args, inst, layout.types):
                    if a is None:
                        continue
                    if isinstance(a, ZVal):
                        c = conj(c, a.expr == self.table.sorts.const(v, t)) if self.table.sorts.info(t).sort == a.expr.sort() else FALSE
                    elif not terms_equal(a, v):
                        self.table.sorts.require_value(a, t, span)
                        ok = False
                        break
                if ok and not z3.is_false(c):
                    out.append((conj(self.present[(name, inst)], c), inst))
            return out
        for flag, vals in self.slots[name]:
            c = flag
            for a, v in zip(args, vals):
                if a is None:
                    continue
                if isinstance(a, ZVal):
                    c = conj(c, _zeq(a.expr, v.expr))
                else:
                    c = conj(c, _zeq(v.expr, self.table.sorts.const(a, v.type)) if self.table.sorts.fits(a, v.type) else FALSE)
            out.append((c, vals))
        return out

    def decode(self, model: z3.ModelRef) -> list[A.Term]:
        """The facts present in ``model``, in a fixed order."""
        facts: list[A.Term] = []
        for (name, inst), var in self.present.items():
            if true_in(model, var):
                facts.append(A.Compound(name, inst) if inst or self.table.layouts[name].types else A.Compound(name, ()))
        for name, rows in self.slots.items():
            seen = []
            for flag, vals in rows:
                if true_in(model, flag):
                    args = tuple(self.table.sorts.decode(model.eval(v.expr, model_completion=True), v.type) for v in vals)
                    fact = A.Compound(name, args)
                    if not any(terms_equal(fact, f) for f in seen):
                        seen.append(fact)
            facts.extend(seen)
        return facts


def _zeq(a: z3.ExprRef, b: z3.ExprRef) -> z3.BoolRef:
    if a.sort() != b.sort():
        if a.sort() in (z3.IntSort(), z3.RealSort()) and b.sort() in (z3.IntSort(), z3.RealSort()):
            return z3.ToReal(a) == z3.ToReal(b) if a.sort() == z3.IntSort() else a == z3.ToReal(b)
        return FALSE
    return a == b
