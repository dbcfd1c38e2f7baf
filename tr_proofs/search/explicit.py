"""An explicit-state oracle for kernel rule *fair-cycle freedom* (untrusted).

The rule (:mod:`tr_proofs.kernel.liveness`) checks a candidate invariant I of
the liveness-to-safety reduction with three unsat queries; where I comes from
does not matter to it.  Spacer finds one, but on a product of a few thousand
world states and dozens of tableau bits it may need minutes.  This module
computes most of it explicitly:

1. **The world graph.**  The reduction's product vector splits into the
   tableau bits (``tableauK:...``) and the rest, the *world* part (the env
   variables, the ``active`` flags: whatever a step reads that is not a
   promise of a tableau).  Breadth first from the first states, Z3 lists
   every pair (w, w') of world parts such that some step leads from a state
   with world part w to one with w' (the tableau bits left free: a projection
   that admits more steps, never fewer).  The set W of world parts found is
   closed under every step, so ``cur ∈ W`` is inductive; past ``limit``
   states the oracle gives up (returns no candidate).
2. **Its SCCs.**  Tarjan's algorithm, numbered so that every edge goes from an
   SCC to itself or a later one: topo(w) never decreases along a run, and
   after the save, topo(copy) ≤ topo(cur).

The strengthening S (1 and 2) goes to the kernel rule as its *oracle*: Spacer
is asked for J on the system restricted to S (it may assume S of the first
state and of the current state of a step), and the candidate is S ∧ J, which
the kernel checks exactly as it checks any other candidate.  A wrong oracle
gives a candidate the kernel rejects, or none: never a proof.  Past
``limit`` world states or ``budget`` seconds the oracle gives none, and
Spacer works on the plain reduction as before.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from typing import Optional

import z3

from ..encode.liveness import Reduction
from ..kernel.liveness import spacer
from ..solver import SolverSettings, free_constants, horn_invariant, new_solver

#: the tableau bits of encode/liveness.py's product (``tableau3:1.0@1``)
_TABLEAU = re.compile(r"^tableau\d+:")

#: the constants of the reduction itself (encode/liveness.py's ``l2s ...``)
_OWN = "l2s "

#: world states past which the oracle gives up and leaves the rule to Spacer
STATE_LIMIT = 5000
#: seconds, at most, that the oracle spends on the world graph
BUDGET = 30.0


@dataclass
class WorldGraph:
    """The explicit world graph of a reduction: ``states`` (tuples of values,
    one per ``vars``), its edges by index, and the topological number of each
    state's SCC (``topo``; every edge goes from a number to itself or a
    larger one)."""

    vars: list[int]  # positions in the reduction's product vector
    states: list[tuple] = field(default_factory=list)
    edges: dict[int, set[int]] = field(default_factory=dict)
    topo: list[int] = field(default_factory=list)
    seconds: float = 0.0


def product_size(red: Reduction) -> int:
    """How many of the current vector's constants are the product's own
    (the rest: the copy, ``saved`` and the ``seen`` flags)."""
    return (len(red.current) - 1 - red.fairness) // 2


def world_positions(red: Reduction) -> list[int]:
    """The world part of the vector: the constants that the step's
    constraints without a tableau bit or a constant of the reduction's own
    (the copy, ``saved``, ``seen``) read from the current state.  (Which
    ones they are decides only the graph's size and precision: with any
    choice the states found are closed under every step.)"""
    read: set[str] = set()
    for c in red.step.background + [c for _, c in red.step.labelled]:
        names = {x.decl().name() for x in free_constants([c])}
        if not any(_TABLEAU.match(x) or x.startswith(_OWN) for x in names):
            read |= names
    return [k for k in range(product_size(red)) if red.current[k].decl().name() in read]


def _value_of(model: z3.ModelRef, x: z3.ExprRef):
    return model.eval(x, model_completion=True)


def _same(xs, values) -> z3.BoolRef:
    return z3.And(*[x == v for x, v in zip(xs, values)]) if xs else z3.BoolVal(True)


class _GiveUp(Exception):
    """The world graph is not to be had (too big, too slow, Z3 unknown)."""


def _models(s: z3.Solver, what: str):
    """The models of ``s`` one by one, the caller blocking each; raises
    _GiveUp on an unknown answer."""
    while True:
        r = s.check()
        if r == z3.unknown:
            raise _GiveUp(f"{what}: Z3 answered unknown ({s.reason_unknown()})")
        if r == z3.unsat:
            return
        yield s.model()


def world_graph(red: Reduction, settings: SolverSettings, *, limit: int = STATE_LIMIT,
                budget: Optional[float] = None) -> tuple[Optional[WorldGraph], str]:
    """The explicit world graph (the module docstring, 1 and 2), or None and
    why not (too many states, out of time, an unknown answer)."""
    start = time.perf_counter()
    seconds = budget if budget is not None else min(BUDGET, settings.timeout / 4)
    g = WorldGraph(world_positions(red))
    first = [red.first[k] for k in g.vars]
    cur = [red.current[k] for k in g.vars]
    after = [red.after[k] for k in g.vars]
    index: dict[tuple[str, ...], int] = {}  # a state's values, as text

    def add(values: tuple) -> tuple[int, bool]:
        key = tuple(v.sexpr() for v in values)
        k = index.get(key)
        if k is not None:
            return k, False
        k = index[key] = len(g.states)
        g.states.append(values)
        g.edges[k] = set()
        if len(g.states) > limit:
            raise _GiveUp(f"more than {limit} world states")
        if time.perf_counter() - start > seconds:
            raise _GiveUp(f"out of time ({seconds:g} s) after {len(g.states)} world states")
        return k, True

    try:
        s = new_solver(settings)
        s.add(*red.init.background, *red.init.goal, *[c for _, c in red.init.labelled])
        for m in _models(s, "the first states"):
            values = tuple(_value_of(m, x) for x in first)
            add(values)
            s.add(z3.Not(_same(first, values)))
        s = new_solver(settings)
        s.add(*red.step.background, *[c for _, c in red.step.labelled])
        frontier = list(range(len(g.states)))
        while frontier:
            s.push()
            s.add(z3.Or(*[_same(cur, g.states[k]) for k in frontier]))
            new: list[int] = []
            for m in _models(s, "a step of the world graph"):
                a = tuple(_value_of(m, x) for x in cur)
                b = tuple(_value_of(m, x) for x in after)
                ka, _ = add(a)  # one of the frontier's, which the query requires
                kb, fresh = add(b)
                if fresh:
                    new.append(kb)
                g.edges[ka].add(kb)
                s.add(z3.Not(z3.And(_same(cur, a), _same(after, b))))
            s.pop()
            frontier = new
    except _GiveUp as exc:
        return None, str(exc)
    g.topo = _topological_sccs(len(g.states), g.edges)
    g.seconds = time.perf_counter() - start
    return g, ""


def _topological_sccs(n: int, edges: dict[int, set[int]]) -> list[int]:
    """Per node, the number of its SCC, numbered so that every edge goes from
    a number to itself or a larger one (Tarjan's algorithm, iterative: it
    finds SCCs in reverse topological order)."""
    order = [0] * n
    low = [0] * n
    done = [False] * n
    on_stack = [False] * n
    comp = [-1] * n
    stack: list[int] = []
    counter = 0
    found = 0
    for root in range(n):
        if done[root]:
            continue
        work = [(root, iter(sorted(edges[root])))]
        done[root] = True
        order[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        while work:
            v, it = work[-1]
            pushed = False
            for w in it:
                if not done[w]:
                    done[w] = True
                    order[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack[w] = True
                    work.append((w, iter(sorted(edges[w]))))
                    pushed = True
                    break
                if on_stack[w]:
                    low[v] = min(low[v], order[w])
            if pushed:
                continue
            work.pop()
            if work:
                u = work[-1][0]
                low[u] = min(low[u], low[v])
            if low[v] == order[v]:
                while True:
                    w = stack.pop()
                    on_stack[w] = False
                    comp[w] = found
                    if w == v:
                        break
                found += 1
    # Tarjan numbers a component only after every component it reaches
    return [found - 1 - c for c in comp]


def _topo_term(g: WorldGraph, xs: list[z3.ExprRef]) -> z3.ArithRef:
    """topo(xs): the SCC number of the world state xs is (-1 outside W)."""
    term: z3.ArithRef = z3.IntVal(-1)
    for values, t in reversed(list(zip(g.states, g.topo))):
        term = z3.If(_same(xs, values), z3.IntVal(t), term)
    return term


def strengthening(red: Reduction, g: WorldGraph) -> z3.BoolRef:
    """S: the current world part is in W; after the save, so is the copy's,
    and the current SCC is the copy's or a later one."""
    n = product_size(red)
    cur = [red.current[k] for k in g.vars]
    copy = [red.current[n + k] for k in g.vars]
    saved = red.current[2 * n]
    in_w = z3.Or(*[_same(cur, v) for v in g.states])
    return z3.And(in_w, z3.Implies(saved, _topo_term(g, copy) <= _topo_term(g, cur)),
                  z3.Implies(saved, _topo_term(g, copy) >= 0))


def explicit_strengthening(red: Reduction, settings: SolverSettings, *, limit: int = STATE_LIMIT,
                           budget: Optional[float] = None) -> tuple[Optional[z3.BoolRef], str]:
    """S of the world graph (the module docstring), or None past ``limit``
    states or ``budget`` seconds (by default a quarter of the per-query
    timeout, at most :data:`BUDGET`), with a note either way."""
    g, why = world_graph(red, settings, limit=limit, budget=budget)
    if g is None:
        return None, why
    return strengthening(red, g), (f"{len(g.states)} world states, {len(set(g.topo))} SCCs, "
                                   f"found in {g.seconds:.1f} s")


def explicit_oracle(red: Reduction, settings: SolverSettings, *, limit: int = STATE_LIMIT,
                    budget: Optional[float] = None) -> tuple[Optional[z3.BoolRef], str]:
    """The oracle of kernel rule fair-cycle freedom: Spacer's J on the system
    restricted to the strengthening S, and the candidate S ∧ J; without S
    (too many world states), Spacer on the reduction as it is."""
    strong, note = explicit_strengthening(red, settings, limit=limit, budget=budget)
    if strong is None:
        invariant, why = spacer(red, settings)
        return (invariant, why) if invariant is not None else (None, f"{why}; no world graph: {note}")
    return restricted_spacer(red, strong, note, settings)


def restricted_spacer(red: Reduction, strong: z3.BoolRef, note: str,
                      settings: SolverSettings) -> tuple[Optional[z3.BoolRef], str]:
    """S ∧ J for Spacer's J of the system restricted to ``strong`` (S): its
    first state and the current state of each step satisfy S."""
    J, why = horn_invariant(red.init.background + red.init.goal + [c for _, c in red.init.labelled]
                            + [red.at(strong, 0)],
                            red.step.background + [c for _, c in red.step.labelled] + [strong],
                            red.bad, red.first, red.current, red.after, settings)
    if J is None:
        return None, f"Spacer found no invariant of the system strengthened by the world graph ({note}): {why}"
    return z3.And(strong, J), f"the invariant: the world graph's strengthening ({note}) and Spacer's"
