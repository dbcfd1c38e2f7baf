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


class Unfit(Exception):
    """The formula has no translation without marks (see Claim.plain)."""


class Claim:
    """The LTL claim.  Each leaf occurrence (a maximal temporal-free
    subformula) is a Boolean ``q<n>`` that the model computes at each visible
    position (SPIN's LTL translation is slow on long propositional labels),
    with an initial value of its own for position 0, before the first state
    (see :meth:`plain`)."""

    def __init__(self):
        self.leaves: list[tuple[Formula, str, int]] = []  # (formula, where, value at position 0)

    def leaf(self, f: Formula, where: str, junk: bool | None = None) -> str:
        self.leaves.append((f, where, 1 if junk else 0))
        return f"q{len(self.leaves) - 1}"

    def formula(self, f: Formula, where: str) -> str:
        """``f`` read from position 0: the plain translation when it has one,
        else the marked one from the first m1 position."""
        if not has_next(f):
            mark = len(self.leaves)
            try:
                return self.plain(_gw(f), where, "keep")
            except Unfit:
                del self.leaves[mark:]
        return f"(!m1 U (m1 && ({self.marked(f, where)})))"

    def plain(self, f: Formula, where: str, mode) -> str:
        """An X-free formula on every visible position.  Its leaves change only
        at the positions of its kind (a state formula at m1, an environment
        formula at m1 and m2), so from position 1 on the sequence of their
        values is the state (or environment) sequence with stuttering, on
        which an X-free formula means the same.  Position 0 comes before the
        first state: each leaf occurrence's value there is chosen so that the
        formula's value at 0 is its value at 1 (``mode`` "keep"), or is forced
        true or false (True, False), or does not matter (None):

            keep G a: a true     keep F a: a false    keep a U b, a W b: a true, b false
            a & b, a or b: as the children (forced through the connective)

        A leaf that must keep its value, or a G forced true (or an F forced
        false), has no such choice: Unfit."""
        tag = f[0]
        flip = {True: False, False: True, None: None, "keep": "keep"}
        if not temporal(f):
            if mode == "keep":
                raise Unfit
            return self.leaf(f, where, mode)
        if tag == "not":
            return f"!({self.plain(f[1], where, flip[mode])})"
        if tag == "imp":
            return self.plain(("or", ("not", f[1]), f[2]), where, mode)
        if tag in ("and", "or"):
            first = {"keep": "keep", None: None}.get(mode, mode)
            if tag == "and":
                second = {"keep": "keep", True: True, False: None, None: None}[mode]
            else:
                second = {"keep": "keep", True: None, False: False, None: None}[mode]
            op = "&&" if tag == "and" else "||"
            return f"(({self.plain(f[1], where, first)}) {op} ({self.plain(f[2], where, second)}))"
        if tag == "G":
            if mode is True:
                raise Unfit
            return f"[]({self.plain(f[1], where, {'keep': True, False: False, None: None}[mode])})"
        if tag == "F":
            if mode is False:
                raise Unfit
            return f"<>({self.plain(f[1], where, {'keep': False, True: True, None: None}[mode])})"
        left = {"keep": True, True: None, False: False, None: None}[mode]
        right = {"keep": False, True: True, False: False, None: None}[mode]
        a, b = self.plain(f[1], where, left), self.plain(f[2], where, right)
        if tag == "U":
            return f"(({a}) U ({b}))"
        if tag == "W":
            return f"(({b}) V (({a}) || ({b})))"
        raise ValueError(f"not a formula: {f!r}")

    def marked(self, f: Formula, where: str) -> str:
        """Over marked positions (module docstring), for a formula with X."""
        m = "m1" if where == "state" else "mp"
        tag = f[0]
        if not temporal(f):
            return self.leaf(f, where)
        if tag == "not":
            return f"!({self.marked(f[1], where)})"
        if tag == "X":
            g = self.marked(f[1], where)
            if where == "state":
                return f"(m1 U (!m1 && (!m1 U (m1 && ({g})))))"
            return f"((m1 && (m1 U (m2 && ({g})))) || (m2 && (m2 U (!mp && (!mp U (m1 && ({g})))))))"
        if tag == "G":
            return f"[](!{m} || ({self.marked(f[1], where)}))"
        if tag == "F":
            return f"<>({m} && ({self.marked(f[1], where)}))"
        a, b = self.marked(f[1], where), self.marked(f[2], where)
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


def _gw(f: Formula) -> Formula:
    """G((A W B) => F B) is G F(B or not A) (where B never comes, A W B is
    G A), which SPIN translates much faster; elsewhere ``f`` itself."""
    if f[0] == "G" and f[1][0] == "imp" and f[1][1][0] == "W" and f[1][2] == ("F", f[1][1][2]) \
            and not temporal(f[1][1][1]) and not temporal(f[1][1][2]):
        a, b = f[1][1][1], f[1][1][2]
        return ("G", ("F", ("or", b, ("not", a))))
    return f


def has_next(f: Formula) -> bool:
    return f[0] == "X" or any(isinstance(g, tuple) and has_next(g) for g in f[1:])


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
    antecedent = [claim.formula(f, "state") for _, f in t.system if not _window(f)]
    antecedent += [claim.formula(f, "physics") for _, f in t.physics]
    goal = claim.formula(prop, "state")
    out.append("bool m1, m2, mp" + "".join(f", q{n} = {junk}" for n, (_, _, junk) in enumerate(claim.leaves)) + ";")
    out.append("bool bad, first = 1" + "".join(f", w{n}" for n in range(len(windows))) + ";")
    out.append("")
    out.append("active proctype robot() {")
    out.append("  do")
    out.append("  :: atomic {")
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
    for n, (f, where, _) in enumerate(claim.leaves):
        out.append(f"       q{n} = {expr(f, 'pre' if where == 'physics' else 'state')};")
    out.append("       m1 = 1; m2 = 0; mp = 1")
    out.append("     }")
    out.append("     };")
    post = [f"q{n} = {expr(f, 'post')}; " for n, (f, where, _) in enumerate(claim.leaves) if where == "physics"]
    out.append(f"     d_step {{ {''.join(post)}m1 = 0; m2 = 1 }}")
    out.append("  od")
    out.append("}")
    out.append("")
    parts = ["[](!bad)"] + antecedent
    out.append(f"ltl property {{ ({' && '.join(parts)}) -> ({goal}) }}")
    return "\n".join(out) + "\n"


@dataclass
class SpinResult:
    verdict: str  # "holds" | "violated" | "failed"
    seconds: float  # translation, spin -a, gcc and pan, wall clock
    detail: str = ""


def check(t: PropTheory, prop: Formula, *, timeout: float = 20.0, workdir: str | None = None) -> SpinResult:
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
