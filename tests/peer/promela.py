"""A propositional TeleoR theory and an LTL property as a Promela model and an
LTL claim, decided by SPIN's acceptance-cycle search (``spin -a``, ``gcc``,
``pan -a``): the peer that tr-prove's verdicts are held against.

The model is written from the theory's meaning (DESIGN.md, "Semantics
(pinned)"), not from tr-proofs' encoding.  One TeleoR state (ε, β, ε′) is one
pass of the loop of process ``robot``: it chooses ε, the percepts and ε′ one
Boolean at a time (unmarked positions), then, in one ``d_step``, evaluates the
procedures as the runtime does (the first rule whose guard holds; a
``commit_while`` rule that fired at the step before continues while its
condition holds; a call with no fireable rule has no active rule and no
actions), sets the ``do`` facts (closed world), checks the sensor and action
assertions, the frame and ``init`` (a state that fails one sets ``bad`` for
good) and marks the position ``m1`` (ε_i); one more step marks it ``m2``
(ε′_i).  ``mp`` is m1 or m2.

The claim is ``([] !bad && system && physics) -> property``.  A state-level
formula (system assumptions, the property) is read at the positions marked
m1, a physics formula at those marked mp (reading ε at m1, ε′ at m2), with
the usual translation to marked positions (m the mark; SPIN's LTL has no X,
and the marks make it needless: a run of m1 or m2 positions is one long)::

    [G f] = [](!m || [f])    [F f] = <>(m && [f])
    [f U g] = (!m || [f]) U (m && [g])      [f W g] = (!m || [f]) W (m && [g])
    [X f] = m1 U (!m1 && (!m1 U (m1 && [f])))                 (states)
    [X f] = (m1 && (m1 U (m2 && [f]))) || (m2 && (m2 U (!mp && (!mp U (m1 && [f])))))   (physics)

and the whole claim at the first m1 position: ``!m1 U (m1 && [f])``.  Every
run has infinitely many marked positions, so that is exact.  Each maximal
temporal-free subformula is a Boolean the model computes at each marked
position (SPIN's LTL translation is slow on long propositional labels).  The
physics assumptions' liveness (their F and W => F) is part of the
antecedent: SPIN's fairness is the theory's.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass

from propositional import Formula, PropTheory


def available() -> str | None:
    """None when spin and gcc are there, else why not."""
    for tool in ("spin", "gcc"):
        if shutil.which(tool) is None:
            return f"{tool} is not installed"
    return None


def _rule_var(proc: str) -> str:
    return f"r_{proc}"


def expr(f: Formula, where: str = "state") -> str:
    """A temporal-free formula as a Promela expression.  ``where``: "state"
    or "pre" (unprimed env in ε, primed in ε′), "post" (every env variable
    in ε′: the consequent of an action assertion, a physics formula at ε′)."""
    tag = f[0]
    if tag == "env":
        name, primed = f[1], f[2]
        return f"{name}p" if primed or where == "post" else name
    if tag == "bel":
        return f[1]
    if tag == "do":
        return f"do_{f[1]}"
    if tag == "call":
        return f"do_{f[1]}"
    if tag == "active":
        return f"({_rule_var(f[1])} == {f[2]})"
    if tag == "true":
        return "true"
    if tag == "not":
        return f"!({expr(f[1], where)})"
    a, b = expr(f[1], where), expr(f[2], where)
    if tag == "and":
        return f"(({a}) && ({b}))"
    if tag == "or":
        return f"(({a}) || ({b}))"
    if tag == "imp":
        return f"(!({a}) || ({b}))"
    raise ValueError(f"not a state formula: {f!r}")


class Claim:
    """The LTL claim over marked positions (module docstring), with every
    maximal temporal-free subformula computed by the model into a Boolean
    ``q<n>`` (SPIN's translation of LTL to a never claim is slow on long
    propositional labels; single variables keep it fast)."""

    def __init__(self):
        self.leaves: dict[tuple[Formula, str], str] = {}

    def leaf(self, f: Formula, where: str) -> str:
        key = (f, where)
        if key not in self.leaves:
            self.leaves[key] = f"q{len(self.leaves)}"
        return self.leaves[key]

    def ltl(self, f: Formula, where: str) -> str:
        m = "m1" if where == "state" else "mp"
        tag = f[0]
        if not temporal(f):
            return self.leaf(f, where)
        if tag == "not":
            return f"!({self.ltl(f[1], where)})"
        if tag == "X":
            g = self.ltl(f[1], where)
            if where == "state":
                # pos 1 lasts one position, then the next pos 1 is the next state
                return f"(m1 U (!m1 && (!m1 U (m1 && ({g})))))"
            # from ε_i (pos 1) to ε′_i (pos 2), from ε′_i to ε_i+1
            return f"((m1 && (m1 U (m2 && ({g})))) || (m2 && (m2 U (!mp && (!mp U (m1 && ({g})))))))"
        if tag == "G" and f[1][0] == "imp" and f[1][1][0] == "W" and f[1][2] == ("F", f[1][1][2]) \
                and not temporal(f[1][1][1]) and not temporal(f[1][1][2]):
            # G((A W B) => F B) is G F(B or not A): where B never comes, A W B is G A
            a, b = f[1][1][1], f[1][1][2]
            return self.ltl(("G", ("F", ("or", b, ("not", a)))), where)
        if tag == "G" and f[1][0] == "F":
            # G(!m || F(m && f)) with infinitely many marked positions
            return f"[]<>({m} && ({self.ltl(f[1][1], where)}))"
        if tag == "G":
            return f"[](!{m} || ({self.ltl(f[1], where)}))"
        if tag == "F":
            return f"<>({m} && ({self.ltl(f[1], where)}))"
        a, b = self.ltl(f[1], where), self.ltl(f[2], where)
        if tag == "and":
            return f"(({a}) && ({b}))"
        if tag == "or":
            return f"(({a}) || ({b}))"
        if tag == "imp":
            return f"(!({a}) || ({b}))"
        if tag == "U":
            return f"((!{m} || ({a})) U ({m} && ({b})))"
        if tag == "W":
            return f"((!{m} || ({a})) W ({m} && ({b})))"
        raise ValueError(f"not a formula: {f!r}")


def _window(f: Formula) -> bool:
    """G(A => X B) with A and B temporal-free."""
    return f[0] == "G" and f[1][0] == "imp" and f[1][2][0] == "X" and not temporal(f[1][1]) and not temporal(f[1][2][1])


def temporal(f: Formula) -> bool:
    return f[0] in ("X", "G", "F", "U", "W") or any(isinstance(g, tuple) and temporal(g) for g in f[1:])


def model(t: PropTheory, prop: Formula) -> str:
    """The Promela model of ``t`` with the claim for ``prop``."""
    procs = list(t.procedures)
    chosen = t.env + [e + "p" for e in t.env] + t.percepts
    out = ["/* generated by tests/peer/promela.py */"]
    out.append("bool " + ", ".join(chosen + [f"do_{a}" for a in t.actions] + [f"do_{p}" for p in procs]) + ";")
    out.append("bool " + ", ".join(f"t_{v}" for v in chosen) + ";")
    out.append("byte " + ", ".join([_rule_var(p) for p in procs] + [f"f_{p}" for p in procs]) + ";")
    claim = Claim()
    # a system assumption G(A => X B) (A, B temporal-free) is checked by the
    # model: A's value at the state before is kept in w<n>
    windows = [f for _, f in t.system if _window(f)]
    antecedent = [claim.ltl(f, "state") for _, f in t.system if not _window(f)]
    antecedent += [claim.ltl(f, "physics") for _, f in t.physics]
    goal = claim.ltl(prop, "state")
    out.append("bool m1, m2, mp" + "".join(f", {q}" for q in claim.leaves.values()) + ";")
    out.append("bool bad, first = 1" + "".join(f", w{n}" for n in range(len(windows))) + ";")
    out.append("")
    out.append("active proctype robot() {")
    out.append("  do")
    out.append("  :: d_step { m1 = 0; m2 = 0; mp = 0 };")
    for v in chosen:
        out.append(f"     if :: t_{v} = 0 :: t_{v} = 1 fi;")
    out.append("     d_step {")
    for v in chosen:
        out.append(f"       {v} = t_{v}; t_{v} = 0;")
    # the procedures, callers first: the active rule, the call below
    callers: dict[str, list[tuple[str, int]]] = {}
    for p in procs:
        for j, r in enumerate(t.procedures[p], start=1):
            if r.action[:1] == ("call",):
                callers.setdefault(r.action[1], []).append((p, j))
    for p in procs:
        if p == "main":
            out.append("       do_main = 1;")
        else:
            src = " || ".join(f"({_rule_var(c)} == {j})" for c, j in callers.get(p, [])) or "0"
            out.append(f"       do_{p} = ({src});")
        rules = t.procedures[p]
        choice = "0"
        for j in range(len(rules), 0, -1):
            g = " && ".join(q if pos else f"!{q}" for q, pos in rules[j - 1].guard) or "1"
            choice = f"(({g}) -> {j} : {choice})"
        for j, r in enumerate(rules, start=1):
            if r.commit is not None:
                q, pos = r.commit
                cond = q if pos else f"!{q}"
                # continued while its condition holds, if it fired at the step before
                choice = f"((f_{p} == {j} && {cond}) -> {j} : {choice})"
        out.append(f"       {_rule_var(p)} = (do_{p} -> {choice} : 0);")
        out.append(f"       f_{p} = {_rule_var(p)};")
    for a in t.actions:
        src = [f"({_rule_var(p)} == {j})" for p in procs for j, r in enumerate(t.procedures[p], start=1)
               if r.action[:1] != ("call",) and a in r.action]
        out.append(f"       do_{a} = ({' || '.join(src) or '0'});")
    checks = []
    for _, left, right in t.sensors:
        checks.append(f"(!({expr(left)}) || ({expr(right)}))")
    for _, left, right in t.action_assumptions:
        checks.append(f"(!({expr(left)}) || ({expr(right, 'post')}))")
    for e in t.framed:
        checks.append(f"({e}p == {e})")
    if t.init is not None:
        checks.append(f"(!first || ({expr(t.init)}))")
    for n, f in enumerate(windows):
        checks.append(f"(first || !w{n} || ({expr(f[1][2][1])}))")
    ok = " && ".join(checks) or "1"
    out.append(f"       bad = bad || !({ok});")
    out.append("       first = 0;")
    for n, f in enumerate(windows):
        out.append(f"       w{n} = {expr(f[1][1])};")
    for (f, where), q in claim.leaves.items():
        out.append(f"       {q} = {expr(f, 'pre' if where == 'physics' else 'state')};")
    out.append("       m1 = 1; m2 = 0; mp = 1")
    out.append("     };")
    post = [f"{q} = {expr(f, 'post')}; " for (f, where), q in claim.leaves.items() if where == "physics"]
    out.append(f"     d_step {{ {''.join(post)}m1 = 0; m2 = 1 }}")
    out.append("  od")
    out.append("}")
    out.append("")
    parts = ["[](!bad)"] + [system for system in antecedent]
    # the claim starts at the first position marked 1 (state 0, reading ε_0)
    out.append(f"ltl property {{ (!m1 U (m1 && ({' && '.join(parts)}))) -> (!m1 U (m1 && ({goal}))) }}")
    return "\n".join(out) + "\n"


@dataclass
class SpinResult:
    verdict: str  # "holds" | "violated" | "failed"
    seconds: float  # translation, spin -a, gcc and pan, wall clock
    detail: str = ""


def check(t: PropTheory, prop: Formula, *, timeout: float = 30.0, workdir: str | None = None) -> SpinResult:
    """SPIN's verdict on ``prop``: an exhaustive acceptance-cycle search of
    the model; "failed" (with the reason) when a step fails or the search is
    not exhaustive."""
    start = time.perf_counter()
    d = tempfile.mkdtemp(prefix="trspin-", dir=workdir)
    try:
        with open(os.path.join(d, "model.pml"), "w") as fh:
            fh.write(model(t, prop))
        steps = [["spin", "-a", "model.pml"],
                 ["gcc", "-O0", "-w", "-DNOREDUCE", "-DVECTORSZ=2048", "-o", "pan", "pan.c"],
                 ["./pan", "-a", "-n", "-m1000000"]]
        out = ""
        for cmd in steps:
            p = subprocess.run(cmd, cwd=d, capture_output=True, text=True, timeout=timeout)
            out = p.stdout + p.stderr
            if p.returncode != 0 and cmd[0] != "./pan":
                return SpinResult("failed", time.perf_counter() - start, f"{cmd[0]}: {out.strip()[-400:]}")
        seconds = time.perf_counter() - start
        m = re.search(r"errors: (\d+)", out)
        if m is None:
            return SpinResult("failed", seconds, "pan printed no error count: " + out.strip()[-400:])
        if "depth too small" in out or "out of memory" in out:
            return SpinResult("failed", seconds, "the search was not exhaustive")
        return SpinResult("violated" if int(m.group(1)) > 0 else "holds", seconds)
    except subprocess.TimeoutExpired:
        return SpinResult("failed", time.perf_counter() - start, f"timed out after {timeout} s")
    finally:
        shutil.rmtree(d, ignore_errors=True)
