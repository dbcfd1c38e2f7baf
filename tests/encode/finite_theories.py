"""Hypothesis strategies: small TeleoR theories over finite domains, and
properties over them, written as theory source text.

Everything is finite so that the lassos of a few states can be enumerated:
one or two closed enumerations (``c ::= a | b``, ``d ::= u | v``), one or two
percepts over them (at most three ground instances in all), two primitive
actions, a task procedure ``main(c)`` of two or three rules and an optional
``sub(c)`` that it calls, boolean and enumerated environment variables, and
random sensor, action, system and physics assumptions (with an ``init`` now
and then).  Guards are conjunctions of percept and relation queries (binding
new variables, matching bound ones or constants), negations, ``exists``,
``forall``, membership and comparisons (now and then through a total
function ``flip``, which actions may call too);
they are well-moded by construction, so every generated theory loads (the
tests require it: a theory that does not load is a bug of the generator or
of the loader, never a reason to skip).

``theory_specs()`` draws a :class:`TheorySpec`; ``properties(spec)`` draws
property texts over it (state formulas, LTL with X G F U W, rigid
quantifiers over the enumerations).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hypothesis import strategies as st

TYPES = {"c": ("a", "b"), "d": ("u", "v")}
PERCEPTS = {"p": ("c",), "q": ("c",), "r": ("c", "d"), "s": ("d",), "bump": ()}
ACTIONS = {"go": ("durative", ("c",)), "turn": ("durative", ("d",)), "beep": ("discrete", ("c",))}
ENV = {"e1": "bool", "e2": "c", "e3": "bool"}


@dataclass
class TheorySpec:
    text: str
    types: tuple[str, ...]
    percepts: tuple[str, ...]
    actions: tuple[str, ...]
    env: tuple[str, ...]
    rules: dict[str, int]  # procedure -> number of rules
    task: str
    calls: tuple[str, ...]  # the call instances a formula may mention
    labels: list[str] = field(default_factory=list)
    relation: bool = False

    def __str__(self) -> str:  # hypothesis prints this on failure
        return self.text


# ------------------------------------------------------------------ guards


class _Scope:
    """The variables of a rule, with their types, bound so far (left to right)."""

    def __init__(self, bound: dict[str, str]):
        self.bound = dict(bound)
        self.fresh = 0

    def new(self, t: str) -> str:
        self.fresh += 1
        name = f"V{self.fresh}"
        self.bound[name] = t
        return name

    def of_type(self, t: str) -> list[str]:
        return [v for v, vt in self.bound.items() if vt == t]


@st.composite
def _arg(draw, scope: _Scope, t: str, *, may_bind: bool, anonymous: bool = True) -> str:
    choices = ["const"] + (["bound"] if scope.of_type(t) else []) + (["new"] if may_bind else [])
    if anonymous:
        choices.append("anon")
    kind = draw(st.sampled_from(choices))
    if kind == "const":
        return draw(st.sampled_from(TYPES[t]))
    if kind == "bound":
        return draw(st.sampled_from(scope.of_type(t)))
    if kind == "anon":
        return "_"
    return "NEW:" + t


def _bind_new(args: list[str], scope: _Scope) -> list[str]:
    out = []
    for a in args:
        out.append(scope.new(a[4:]) if a.startswith("NEW:") else a)
    return out


@st.composite
def _literal(draw, scope: _Scope, percepts: tuple[str, ...], relation: bool = False, fun: bool = False) -> str:
    kinds = ["percept", "percept", "not"]
    typed = [t for t in TYPES if scope.of_type(t)]
    if typed:
        kinds += ["compare", "bind", "in"]
    unary = [p for p in percepts if PERCEPTS[p] == ("c",)]
    if unary:
        kinds += ["exists", "not exists", "forall"]
    if relation:
        kinds += ["rel", "not rel"]
    kind = draw(st.sampled_from(kinds))
    if kind in ("rel", "not rel"):
        arg = _bind_new([draw(_arg(scope, "c", may_bind=(kind == "rel"), anonymous=False))], scope)[0]
        return f"ok({arg})" if kind == "rel" else f"not ok({arg})"
    if kind in ("exists", "not exists"):
        p = draw(st.sampled_from(unary))
        if kind == "exists":
            return f"(exists W {p}(W))"
        return f"not exists W {p}(W)"
    if kind == "forall":
        a = draw(st.sampled_from(unary))
        b = draw(st.sampled_from([u for u in unary if u != a] or unary))
        return f"forall W ({a}(W) => {b}(W))"
    if kind == "in":
        t = draw(st.sampled_from(typed))
        v = draw(st.sampled_from(scope.of_type(t)))
        items = draw(st.lists(st.sampled_from(TYPES[t]), min_size=1, max_size=2, unique=True))
        return f"{v} in [{', '.join(items)}]"
    if kind in ("percept", "not"):
        name = draw(st.sampled_from(percepts))
        args = [draw(_arg(scope, t, may_bind=(kind == "percept"))) for t in PERCEPTS[name]]
        args = _bind_new(args, scope)
        text = f"{name}({', '.join(args)})"
        return text if kind == "percept" else f"not {text}"
    t = draw(st.sampled_from(typed))
    left = draw(st.sampled_from(scope.of_type(t)))
    if kind == "bind":
        # V = value binds a new variable (the other side is ground)
        value = draw(st.sampled_from(list(TYPES[t]) + scope.of_type(t)))
        return f"{scope.new(t)} = {value}"
    right = draw(st.sampled_from(list(TYPES[t]) + scope.of_type(t)))
    op = draw(st.sampled_from(["=", "\\="]))
    if fun and t == "c" and draw(st.booleans()):
        left = f"flip({left})"  # a function in a guard: its first matching rule
    return f"{left} {op} {right}"


@st.composite
def _guard(draw, scope: _Scope, percepts: tuple[str, ...], last: bool, relation: bool = False, fun: bool = False) -> str:
    if last and draw(st.integers(0, 9)) < 7:
        return "true"
    n = draw(st.integers(1, 2))
    return " & ".join(draw(_literal(scope, percepts, relation, fun)) for _ in range(n))


@st.composite
def _relation(draw, percepts: tuple[str, ...]) -> str:
    """``rel ok(?c)``: facts and rules over percepts (non-recursive)."""
    lines = ["rel ok(?c)"]
    for value in TYPES["c"]:
        if draw(st.booleans()):
            lines.append(f"ok({value})")
    binders = [f"{p}(U{', _' * (len(PERCEPTS[p]) - 1)})" for p in percepts if PERCEPTS[p][:1] == ("c",)]
    binders += [f"U = {v}" for v in TYPES["c"]]
    for _ in range(draw(st.integers(0 if len(lines) > 1 else 1, 2))):
        # the argument is an output (?): the body's first literal binds U
        scope = _Scope({"U": "c"})
        body = draw(st.sampled_from(binders))
        if draw(st.booleans()):
            body += " & " + draw(_literal(scope, percepts))
        lines.append(f"ok(U) <= {body}")
    return "\n".join(lines)


@st.composite
def _action(draw, scope: _Scope, actions: tuple[str, ...], callee: str | None, fun: bool = False) -> str:
    kinds = ["empty", "prims", "prims"] + (["call", "call"] if callee else [])
    kind = draw(st.sampled_from(kinds))
    if kind == "empty":
        return "()"

    def arg(t: str) -> str:
        a = draw(_arg(scope, t, may_bind=False, anonymous=False))
        # the runtime evaluates a function call in an action
        return f"flip({a})" if fun and t == "c" and draw(st.booleans()) else a

    if kind == "call":
        return f"{callee}({arg('c')})"
    chosen = draw(st.lists(st.sampled_from(actions), min_size=1, max_size=2, unique=True))
    items = []
    for name in chosen:
        items.append(f"{name}({', '.join(arg(t) for t in ACTIONS[name][1])})")
    return ", ".join(items)


# a total function on c (the catch-all rule covers unnamed values of an open c)
FLIP = "fun flip(c) -> c\nflip(a) -> b\nflip(_) -> a"


@st.composite
def _procedure(draw, name: str, param: str, n_rules: int, percepts, actions, callee, relation: bool = False,
               fun: bool = False) -> str:
    lines = [f"{name}({param}) {{"]
    for j in range(n_rules):
        scope = _Scope({param: "c"})
        guard = draw(_guard(scope, percepts, last=(j == n_rules - 1), relation=relation, fun=fun))
        action = draw(_action(scope, actions, callee, fun))
        lines.append(f"    {guard} ~> {action}")
    lines.append("}")
    return "\n".join(lines)


# -------------------------------------------------------------- formulas


def _state_atoms(spec: TheorySpec, *, primes: bool = True) -> list[str]:
    atoms = []
    for e in spec.env:
        if ENV[e] == "bool":
            atoms.append(e)
            if primes:
                atoms.append(f"{e}'")
        else:
            atoms += [f"{e} = a", f"{e} \\= b"]
            if primes:
                atoms.append(f"{e}' = b")
    for p in spec.percepts:
        ts = PERCEPTS[p]
        atoms.append(f"bel {p}({', '.join(TYPES[t][0] for t in ts)})")
        if ts:
            atoms.append(f"(exists Z. bel {p}({', '.join(['Z'] + ['_'] * (len(ts) - 1))}))")
    if spec.relation:
        atoms += ["bel ok(a)", "(exists Z. bel ok(Z))"]
    for a in spec.actions:
        ts = ACTIONS[a][1]
        atoms.append(f"do {a}({TYPES[ts[0]][-1]})")
        atoms.append(f"(exists Z. do {a}(Z))")
    atoms.append("do ()")
    for call in spec.calls:
        proc = call.split("(")[0]
        atoms.append(f"do {call}")
        for j in range(1, spec.rules[proc] + 1):
            atoms.append(f"active({call}, {j})")
    return atoms


def _env_atoms(spec: TheorySpec) -> list[str]:
    out = []
    for e in spec.env:
        out += [e, f"not {e}"] if ENV[e] == "bool" else [f"{e} = a", f"{e} = b"]
    return out


@st.composite
def formulas(draw, atoms: list[str], depth: int, temporal: bool = True) -> str:
    if depth <= 0 or draw(st.integers(0, 3)) == 0:
        return draw(st.sampled_from(atoms))
    ops = ["not", "&", "or", "=>"] + (["X", "F", "G", "U", "W", "G", "F"] if temporal else [])
    op = draw(st.sampled_from(ops))
    sub = lambda: draw(formulas(atoms, depth - 1, temporal))  # noqa: E731
    if op in ("not", "X", "F", "G"):
        return f"{op}({sub()})"
    return f"({sub()}) {op} ({sub()})"


@st.composite
def state_formulas(draw, spec: TheorySpec, depth: int = 2) -> str:
    return draw(formulas(_state_atoms(spec), depth, temporal=False))


@st.composite
def properties(draw, spec: TheorySpec) -> str:
    """A property over the spec's states: often ``G P`` with P a state
    formula (proofs happen), otherwise LTL of depth three or a rigid
    quantifier over ``c`` around a temporal formula."""
    atoms = _state_atoms(spec)
    kind = draw(st.sampled_from(["invariant", "invariant", "window", "ltl", "ltl", "rigid"]))
    if kind == "invariant":
        return f"G({draw(state_formulas(spec))})"
    if kind == "window":
        return f"G(({draw(state_formulas(spec, 1))}) => X({draw(state_formulas(spec, 1))}))"
    if kind == "ltl":
        return draw(formulas(atoms, 3))
    quant = draw(st.sampled_from(["exists", "forall"]))
    uses = [f"bel {p}(Y{', _' * (len(PERCEPTS[p]) - 1)})" for p in spec.percepts if PERCEPTS[p][:1] == ("c",)]
    uses += [f"do {a}(Y)" for a in spec.actions if ACTIONS[a][1][0] == "c"]
    uses += [f"{e} = Y" for e in spec.env if ENV[e] == "c"]
    if not uses:
        return draw(formulas(atoms, 3))
    body = draw(formulas(atoms + uses, 2))
    anchor = draw(st.sampled_from(uses))
    op = draw(st.sampled_from(["G", "F"]))
    return f"{quant} Y: c. {op}(({anchor}) => ({body}))"


# --------------------------------------------------------------- theories


@st.composite
def _assumptions(draw, spec: TheorySpec, actuated: list[str]) -> list[str]:
    env_atoms = _env_atoms(spec)
    bel_atoms = [a for a in _state_atoms(spec, primes=False) if "bel " in a]
    do_atoms = [a for a in _state_atoms(spec, primes=False) if "do " in a and "active" not in a]
    out = []
    for n in range(draw(st.integers(0, 4))):
        kind = draw(st.sampled_from(["sensor", "action", "system", "system", "system", "physics"]))
        label = f"({kind[0]}{n})"
        if kind == "sensor":
            left = draw(st.sampled_from(env_atoms))
            right = draw(formulas(bel_atoms, 1, temporal=False))
            out.append(f"assume {label} sensor: {left} |- {right}")
        elif kind == "action":
            one_point = [f"forall Z. do {a}(Z) |- {e} = Z" for a in spec.actions for e in spec.env
                         if ENV[e] == ACTIONS[a][1][0] and ENV[e] != "bool"]
            if one_point and draw(st.integers(0, 2)) > 0:
                out.append(f"assume {label} action: {draw(st.sampled_from(one_point))}")
            else:
                left = draw(formulas(do_atoms + bel_atoms, 1, temporal=False))
                right = draw(st.sampled_from(env_atoms))
                out.append(f"assume {label} action: {left} |- {right}")
        elif kind == "system":
            windows = [f"G({e}' => X {e})" for e in spec.env if ENV[e] == "bool"]
            windows += [f"forall K. G({e}' = K => X({e} = K))" for e in spec.env if ENV[e] != "bool"]
            shape = draw(st.sampled_from(["window", "window", "ltl"]))
            if shape == "window" and windows:
                out.append(f"assume {label} system: {draw(st.sampled_from(windows))}")
            else:
                body = draw(formulas(_state_atoms(spec), 2))
                out.append(f"assume {label} system: G(F({draw(st.sampled_from(_state_atoms(spec)))})) & ({body})"
                           if draw(st.booleans()) else f"assume {label} system: {body}")
        else:
            a, b = draw(st.sampled_from(env_atoms)), draw(st.sampled_from(env_atoms))
            shape = draw(st.sampled_from([f"G(({a} W {b}) => F {b})", f"G({a} => F {b})", f"G F {a}", f"F G {a}",
                                          draw(formulas(env_atoms, 2))]))
            out.append(f"assume {label} physics: {shape}")
        spec.labels.append(label)
    return out


@st.composite
def theory_specs(draw) -> TheorySpec:
    types = ("c", "d") if draw(st.booleans()) else ("c",)
    # now and then c is open (a | b | ...): the runtime accepts other atoms,
    # and brute force tries one of them (c#1) in percepts and the environment
    open_c = draw(st.integers(0, 3)) == 0
    usable = [p for p in PERCEPTS if all(t in types for t in PERCEPTS[p])]
    # at most three ground percept instances, so that stores are few
    while True:
        percepts = tuple(sorted(draw(st.lists(st.sampled_from(usable), min_size=1, max_size=2, unique=True))))
        if sum(_instances(p, open_c) for p in percepts) <= 3:
            break
    percepts = tuple(sorted(percepts, key=lambda p: usable.index(p)))
    acts = [a for a in ACTIONS if all(t in types for t in ACTIONS[a][1])]
    actions = tuple(sorted(draw(st.lists(st.sampled_from(acts), min_size=1, max_size=2, unique=True))))
    env = tuple(sorted(draw(st.lists(st.sampled_from(list(ENV)), min_size=1, max_size=2, unique=True))))
    with_sub = draw(st.booleans())
    n_main = draw(st.integers(2, 3))
    n_sub = draw(st.integers(1, 2)) if with_sub else 0
    task_arg = draw(st.sampled_from(TYPES["c"]))
    rules = {"main": n_main}
    calls = [f"main({task_arg})"]
    if with_sub:
        rules["sub"] = n_sub
        calls += ["sub(a)", "sub(b)"]
    spec = TheorySpec("", types, percepts, actions, env, rules, f"main({task_arg})", tuple(calls))
    relation = draw(st.integers(0, 2)) == 0
    spec.relation = relation

    lines = ["% generated by tests/encode/finite_theories.py"]
    for t in types:
        lines.append(f"def {t} ::= {' | '.join(TYPES[t])}{' | ...' if t == 'c' and open_c else ''}")
    lines.append("percept " + ", ".join(f"{p}({', '.join(PERCEPTS[p])})" for p in percepts))
    for kw in ("durative", "discrete"):
        mine = [a for a in actions if ACTIONS[a][0] == kw]
        if mine:
            lines.append(f"{kw} " + ", ".join(f"{a}({', '.join(ACTIONS[a][1])})" for a in mine))
    if relation:
        lines.append(draw(_relation(percepts)))
    fun = draw(st.integers(0, 2)) == 0
    if fun:
        lines.append(FLIP)
    lines.append("tel main(c)")
    lines.append(draw(_procedure("main", "X", n_main, percepts, actions, "sub" if with_sub else None, relation, fun)))
    if with_sub:
        lines.append("tel sub(c)")
        lines.append(draw(_procedure("sub", "Y", n_sub, percepts, actions, None, relation, fun)))
    lines.append("env " + ", ".join(f"{e} : {ENV[e]}" for e in env))
    actuated: list[str] = []
    if draw(st.booleans()):
        actuated = draw(st.lists(st.sampled_from(env), min_size=1, unique=True))
        lines.append("actuated " + ", ".join(actuated))
    if draw(st.integers(0, 3)) == 0:
        lines.append(f"init {draw(formulas(_state_atoms(spec, primes=False), 1, temporal=False))}")
    lines += draw(_assumptions(spec, actuated))
    lines.append(f"task {spec.task}")
    spec.text = "\n".join(lines) + "\n"
    return spec


def _instances(p: str, open_c: bool) -> int:
    n = 1
    for t in PERCEPTS[p]:
        n *= len(TYPES[t]) + (1 if t == "c" and open_c else 0)
    return n
