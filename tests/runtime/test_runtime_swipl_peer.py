"""Peer check: the same queries answered by SWI-Prolog on generated rule sets.

Random stratified rule sets over percept facts ``e(int, int)`` and ``q(int)``
(delivered in a random order), with conjunctions, negation as failure on
ground goals (and with ``_``), ``\\=``, ``<``, committed rules
(``H :: C <= B``, Prolog's ``H :- C, !, B``), calls of earlier relations and a
recursive ``path`` over an acyclic ``e``.  Every solution of every relation, in
order and with repeats, must be the same as SWI-Prolog's.

Needs ``swipl`` (Debian's swi-prolog-nox); skipped with a reason without it."""

from __future__ import annotations

import random
import shutil
import subprocess

import pytest
from rt_support import program

from tr_proofs.lang import ast as A
from tr_proofs.lang.printer import print_term
from tr_proofs.runtime.solve import Solver
from tr_proofs.runtime.store import BeliefStore

SWIPL = shutil.which("swipl")
PROGRAMS = 120
SEED = 20190923
VARS = ["A", "B", "C", "D"]


def _term(x) -> str:
    return x if isinstance(x, str) else str(x)


class Gen:
    """A random rule set, written both in QuLog (for tr-proofs) and Prolog."""

    def __init__(self, rng: random.Random, index: int):
        self.rng = rng
        self.prefix = f"p{index}_"
        pairs = [(x, y) for x in range(5) for y in range(x + 1, 5)]
        rng.shuffle(pairs)
        self.e = pairs[: rng.randint(0, 7)]
        singles = list(range(5))
        rng.shuffle(singles)
        self.q = singles[: rng.randint(0, 4)]
        self.arity: dict[str, int] = {"path": 2}
        self.rules: list[tuple[str, tuple, list, list, bool]] = [
            ("path", ("A", "B"), [("e", ("A", "B"))], [], False),
            ("path", ("A", "C"), [("e", ("A", "B")), ("path", ("B", "C"))], [], False),
        ]
        for k in range(1, 4):
            name = f"r{k}"
            self.arity[name] = rng.choice([1, 2])
            for _ in range(rng.randint(1, 3)):
                self.rules.append(self._rule(name, k))

    def _arg(self, pool: list[str]):
        r = self.rng.random()
        if r < 0.15:
            return self.rng.randint(0, 4)
        if r < 0.25:
            return "_"
        return self.rng.choice(pool)

    def _rule(self, name: str, k: int):
        rng = self.rng
        callable_rels = ["e", "q", "path"] + [f"r{j}" for j in range(1, k)]
        positives = []
        for _ in range(rng.randint(1, 2)):
            rel = rng.choice(callable_rels)
            arity = 1 if rel == "q" else 2 if rel in ("e", "path") else self.arity[rel]
            positives.append((rel, tuple(self._arg(VARS[:3]) for _ in range(arity))))
        bound = []
        for _, args in positives:
            for a in args:
                if isinstance(a, str) and a != "_" and a not in bound:
                    bound.append(a)
        head = []
        for i in range(self.arity[name]):
            if bound and rng.random() < 0.8:
                head.append(rng.choice(bound))
            else:
                head.append(rng.randint(0, 4))
        tests = []
        if bound:
            for _ in range(rng.randint(0, 2)):
                kind = rng.choice(["not_e", "not_q", "neq", "lt"])
                s, t = rng.choice(bound), rng.choice(bound + ["_"] if kind.startswith("not") else bound)
                if kind == "not_e":
                    tests.append(("not", ("e", (s, t))))
                elif kind == "not_q":
                    tests.append(("not", ("q", (s,))))
                elif kind == "neq":
                    tests.append(("\\=", (s, t)))
                else:
                    tests.append(("<", (s, t)))
        body = positives + tests
        committed = len(body) > 1 and rng.random() < 0.3
        split = rng.randint(1, len(positives)) if committed else 0
        return (name, tuple(head), body[:split] if committed else body, body[split:] if committed else [], committed)

    # ---- QuLog
    def _qlit(self, lit) -> str:
        op, args = lit
        if op == "not":
            return "not " + self._qlit(args)
        if op in ("\\=", "<"):
            return f"{_term(args[0])} {op} {_term(args[1])}"
        return f"{op}(" + ", ".join(_term(a) for a in args) + ")"

    def qulog(self) -> str:
        lines = ["percept e(int, int), q(int)"]
        for name, head, first, rest, committed in self.rules:
            h = f"{name}(" + ", ".join(_term(a) for a in head) + ")"
            if committed:
                text = f"{h} :: " + " & ".join(self._qlit(x) for x in first)
                if rest:
                    text += " <= " + " & ".join(self._qlit(x) for x in rest)
            else:
                text = f"{h} <= " + " & ".join(self._qlit(x) for x in first)
            lines.append(text)
        return "\n".join(lines)

    # ---- Prolog
    def _plit(self, lit) -> str:
        op, args = lit
        if op == "not":
            return "\\+ " + self._plit(args)
        if op in ("\\=", "<"):
            return f"{_term(args[0])} {op} {_term(args[1])}"
        return f"{self.prefix}{op}(" + ", ".join(_term(a) for a in args) + ")"

    def prolog(self) -> str:
        p = self.prefix
        lines = [f":- dynamic {p}e/2, {p}q/1, " + ", ".join(f"{p}{n}/{a}" for n, a in self.arity.items()) + "."]
        lines += [f"{p}e({x}, {y})." for x, y in self.e]
        lines += [f"{p}q({x})." for x in self.q]
        for name, head, first, rest, committed in self.rules:
            h = f"{p}{name}(" + ", ".join(_term(a) for a in head) + ")"
            body = [self._plit(x) for x in first]
            if committed:
                body += ["!"] + [self._plit(x) for x in rest]
            lines.append(f"{h} :- " + ", ".join(body) + ".")
        return "\n".join(lines)

    def queries(self) -> list[tuple[str, int]]:
        return list(self.arity.items())

    def percepts(self) -> list[str]:
        return [f"e({x}, {y})" for x, y in self.e] + [f"q({x})" for x in self.q]


def ours(gen: Gen) -> dict:
    from tr_proofs.syntax.parser import parse_term

    prog = program(gen.qulog())
    solver = Solver(prog, step_limit=2_000_000)
    store = BeliefStore(prog, [parse_term(t) for t in gen.percepts()])
    answers = {}
    for name, arity in gen.queries():
        names = [f"X{i}" for i in range(arity)]
        query = A.Query(A.Compound(name, tuple(A.Var(n) for n in names)))
        answers[name] = [" ".join(print_term(s[n]) for n in names) for s in solver.solve(query, store, {})]
    return answers


def swipl_answers(gens: list[Gen], tmp_path) -> list[dict]:
    lines = [":- style_check(-singleton).", ":- style_check(-discontiguous)."]
    for g in gens:
        lines.append(g.prolog())
    main = []
    for i, g in enumerate(gens):
        for name, arity in g.queries():
            xs = ", ".join(f"X{k}" for k in range(arity))
            show = ", write(' '), ".join(f"write(X{k})" for k in range(arity))
            main.append(f"format('BEGIN ~w ~w~n', [{i}, {name}]), forall({g.prefix}{name}({xs}), ({show}, nl))")
    lines.append(":- initialization(main, main).")
    lines.append("main :- " + ", ".join(main) + ".")
    path = tmp_path / "peer.pl"
    path.write_text("\n".join(lines) + "\n")
    done = subprocess.run([SWIPL, "-q", str(path)], capture_output=True, text=True, timeout=120)
    if done.returncode != 0:
        raise AssertionError(f"swipl failed: {done.stderr[:2000]}")
    results: list[dict] = [dict() for _ in gens]
    current = None
    for line in done.stdout.splitlines():
        if line.startswith("BEGIN "):
            _, i, name = line.split()
            current = results[int(i)].setdefault(name, [])
        else:
            current.append(line)
    for i, g in enumerate(gens):
        for name, _ in g.queries():
            results[i].setdefault(name, [])
    return results


@pytest.mark.skipif(SWIPL is None, reason="swipl is not installed (Debian: apt-get install swi-prolog-nox); the peer check needs it")
def test_solutions_agree_with_swi_prolog(tmp_path):
    rng = random.Random(SEED)
    gens = [Gen(rng, i) for i in range(PROGRAMS)]
    theirs = swipl_answers(gens, tmp_path)
    nonempty = 0
    for gen, expected in zip(gens, theirs):
        got = ours(gen)
        assert got == expected, f"disagreement on\n{gen.qulog()}\npercepts {gen.percepts()}"
        nonempty += sum(1 for v in got.values() if v)
    # the generator must exercise something: most relations have solutions
    assert nonempty > PROGRAMS
