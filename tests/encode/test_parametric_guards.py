"""Guards with symbolic list parameters (encode/parametric.py) mean what the
runtime computes: for random lists and belief stores, the symbolic active
rule of makeTower(L), the action it takes, and the goal of the called
procedure agree with the runtime's own evaluation of the ground call."""

import random
from pathlib import Path

import pytest
import z3

from tr_proofs.encode.parametric import ListEvaluator, goal_of, instantiate, percept_stores, symbolic_calls
from tr_proofs.encode.sorts import Sorts
from tr_proofs.encode.symbolic import ZVal, disj
from tr_proofs.lang import ast as A
from tr_proofs.lang.printer import print_term
from tr_proofs.logic.theory import load_theory
from tr_proofs.runtime.solve import Solver
from tr_proofs.runtime.store import BeliefStore

ROOT = Path(__file__).resolve().parents[2]
CORPUS = ROOT.parent / "shared" / "corpus" / "qulog-examples" / "towers__towerBuilder.qlg"
pytestmark = pytest.mark.skipif(not CORPUS.exists(), reason="the corpus is not beside the repository")
BLOCKS = range(1, 17)


def _num(v):
    return A.Num.of(v)


def _ground(val, values):
    if isinstance(val, ZVal):
        return values[str(val.expr)]
    if isinstance(val, A.ListTerm):
        return A.ListTerm(tuple(_ground(i, values) for i in val.items))
    if isinstance(val, A.Compound):
        return A.Compound(val.functor, tuple(_ground(a, values) for a in val.args))
    return val


def _truth(expr, consts, items, store_preds, facts):
    """The value of a Z3 condition for one ground list and one store: the
    list's constants replaced by the items, each percept predicate by the
    store's facts."""
    pairs = [(x, z3.IntVal(v)) for x, v in zip(consts, items)]
    e = z3.substitute(expr, *pairs) if pairs else expr
    funs = []
    for name, (decl, types) in store_preds.items():
        xs = [z3.Var(i, z3.IntSort()) for i in range(len(types))]
        rows = [f[1:] for f in facts if f[0] == name]
        body = z3.Or([z3.And([x == v for x, v in zip(xs, row)]) for row in rows]) if rows else z3.BoolVal(False)
        funs.append((decl, body))
    e = z3.simplify(z3.substitute_funs(e, *funs))
    assert z3.is_true(e) or z3.is_false(e), e
    return z3.is_true(e)


def _store(rng, items):
    facts = set()
    if items and rng.random() < 0.6:
        # the list stacked in order (maybe not all of it), maybe covered
        k = rng.randint(1, len(items))
        part = items[-k:]
        facts.add(("on_table", part[-1]))
        for a, b in zip(part, part[1:]):
            facts.add(("on", a, b))
        if rng.random() < 0.5:
            facts.add(("on", rng.choice(BLOCKS), part[0]))
    for _ in range(rng.randint(0, 4)):
        kind = rng.choice(["on", "on_table", "holding"])
        a = rng.choice(items) if items and rng.random() < 0.7 else rng.choice(BLOCKS)
        facts.add(("on", a, rng.choice(BLOCKS)) if kind == "on" else (kind, a))
    return facts


def test_symbolic_guards_agree_with_the_runtime():
    theory = load_theory(str(ROOT / "theories" / "tower_builder.tr"))
    program = theory.program
    sorts = Sorts(program)
    ev = ListEvaluator(program, sorts, depth_limit=30)
    (ps,) = percept_stores(program, sorts, 1)
    proc = program.procedures["makeTower"].definition
    solver = Solver(program)
    rng = random.Random(7)
    checked = {i: 0 for i in range(1, 6)}
    for sc in symbolic_calls(program, sorts, "makeTower", 4):
        n = sc.lengths[0]
        consts = [x for x, _t in sc.constants]
        sols = [ev.solve(r.guard, ps, sc.params) for r in proc.rules]
        holds = [disj(s.constraint for s in ss) for ss in sols]
        for _ in range(25):
            items = [rng.choice(BLOCKS[:6]) for _ in range(n)]  # repeats included
            facts = _store(rng, items)
            store = BeliefStore(program, [A.Compound(f[0], tuple(_num(v) for v in f[1:])) for f in facts])
            call_list = A.ListTerm(tuple(_num(v) for v in items))
            values = {str(x): _num(v) for x, v in zip(consts, items)}
            runtime_rule = next((i for i, r in enumerate(proc.rules, 1)
                                 if solver.first(r.guard, store, {"Blocks": call_list}) is not None), None)
            symbolic_rule = next((i for i, h in enumerate(holds, 1) if _truth(h, consts, items, ps.preds, facts)), None)
            assert symbolic_rule == runtime_rule, (items, facts)
            if runtime_rule is None or runtime_rule == 1:
                continue
            checked[runtime_rule] += 1
            rule = proc.rules[runtime_rule - 1]
            theta = solver.first(rule.guard, store, {"Blocks": call_list})
            expected = A.substitute_term(rule.action.items[0], theta)
            held = [s for s in sols[runtime_rule - 1] if _truth(s.constraint, consts, items, ps.preds, facts)]
            calls = {print_term(_ground(instantiate(rule.action.items[0], s.bindings, None), values)) for s in held}
            assert calls == {print_term(expected)}, (items, facts)
            # the callee's goal, symbolically and by the runtime
            d = instantiate(rule.action.items[0], held[0].bindings, None)
            g, guard = goal_of(ev, program, d, ps, None)
            callee = program.procedures[expected.functor].definition
            params = {p.name: a for p, a in zip(callee.params, expected.args)}
            assert _truth(g, consts, items, ps.preds, facts) == (solver.first(guard, store, params) is not None)
    assert all(checked[i] > 0 for i in (2, 3, 4, 5)), checked
