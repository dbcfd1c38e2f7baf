"""Hypothesis strategies: small TeleoR theories over finite domains, and
properties over them, written as theory source text.

Everything is finite so that the lassos of a few states can be enumerated:
one to three enumerations (``c ::= a | b``, now and then open, ``d ::= u |
v``, the range ``n ::= 0 .. 2``), percepts over them (at most three ground
instances in all, four with the numeric percept ``m(n)``), primitive actions,
a task procedure ``main(c)`` of two or three rules, an optional ``sub(c)``
that it calls and, with the numeric part, a ``calc(num)`` that it calls with
numbers spelt differently (``calc(1)`` and ``calc(1.0)`` are one call value),
boolean and enumerated environment variables, and random sensor, action,
system and physics assumptions (with an ``init`` now and then).

The guards draw from every construct the encoder accepts (the coverage test,
tests/encode/test_coverage.py, fails when one of them is never drawn):
percept and relation queries binding new variables, matching bound ones or
constants, anonymous variables, negation, ``exists``, ``forall``, ``once``,
membership (``in``, ``member``, ``<>``, ``#``), every comparison
(``= \\= == \\== =@ =:= =\\= < > =< >= @< @> @=< @>=``), tuples and compound
data terms, and arithmetic (``+ - * / // mod rem **``, ``abs floor ceiling
round``) on big and exact values: symbolically on percept values, statically
on procedure parameters.  Relations have facts, ``::`` committed rules and
recursion; functions have guards, a catch-all rule, and one (``pick``) whose
guard has several solutions.  Rules may carry ``commit_while`` or
``or_while``.  They are well-moded by construction, so every generated theory
loads (the tests require it: a theory that does not load is a bug of the
generator or of the loader, never a reason to skip).

``theory_specs()`` draws a :class:`TheorySpec`; ``properties(spec)`` draws
property texts over it (state formulas, LTL with X G F U W, rigid and typed
quantifiers, constants of an open enumeration that the program never names).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hypothesis import strategies as st

TYPES = {"c": ("a", "b"), "d": ("u", "v"), "n": (0, 1, 2)}
#: the value of an open ``c`` that the program never names; brute force tries
#: it, and formulas mention it now and then (issue 9 H)
OPEN_VALUE = "z"
PERCEPTS = {"p": ("c",), "q": ("c",), "r": ("c", "d"), "s": ("d",), "bump": (), "m": ("n",)}
ACTIONS = {"go": ("durative", ("c",)), "turn": ("durative", ("d",)), "beep": ("discrete", ("c",)),
           "show": ("durative", ("num",))}
ENV = {"e1": "bool", "e2": "c", "e3": "bool"}
BIG = "100000000000000003"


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
    open_c: bool = False
    features: set[str] = field(default_factory=set)  # optional parts drawn: relation, fun, pick, chain, calc, ...

    def __str__(self) -> str:  # hypothesis prints this on failure
        return self.text


@dataclass
class _Parts:
    """What the program declares, for the guards to use."""

    percepts: tuple[str, ...]
    relation: bool = False
    fun: bool = False
    pick: bool = False
    chain: bool = False
    unbound_negation: bool = False


# ------------------------------------------------------------------ guards


class _Scope:
    """The variables of a rule, with their types, bound so far (left to right).
    ``static``: those bound to a value known when the program is instantiated
    (a procedure's parameters), on which every operator is evaluated."""

    def __init__(self, bound: dict[str, str]):
        self.bound = dict(bound)
        self.static = set(bound)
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
        return str(draw(st.sampled_from(TYPES[t])))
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


# arithmetic the encoder evaluates on values from percepts (symbolically)
SYMBOLIC_EXPRS = ("{v} + 100000000000000000", "{v} - 1", "{v} * " + BIG, "{v} / 3", "-{v}", "abs({v} - 1)",
                  "floor({v} / 2)", "ceiling({v} / 2)", "round({v} / 4)", "6 / {v}")
SYMBOLIC_VALUES = ("0", "1", "2", "1/3", "0.5", "1.0", "6/2", "100000000000000001", "2 * " + BIG)
NUMERIC_CMPS = ("=:=", "=\\=", "<", ">", "=<", ">=", "=", "\\=")
# and on static values (a procedure's parameter): every operator, exactly
STATIC_EXPRS = SYMBOLIC_EXPRS + ("{v} // 2", "{v} mod 2", "{v} rem 2", BIG + " rem ({v} + 1)", "-" + BIG + " // ({v} + 2)",
                                 "{v} ** 2", "2 ** ({v} + 64)", "({v} + 1) ** -1", "{v} mod -2", "6 // {v}",
                                 "{v} << 3", "(" + BIG + " >> ({v} + 1))", "({v} /\\ 6)", "({v} \\/ 5)", "{v} << -1")
IDENTITY = ("==", "\\==", "=@")
STATIC_CMPS = NUMERIC_CMPS + ("==", "\\==", "=@", "@<", "@>", "@=<", "@>=")


_OPERANDS = {"+": ("100000000000000000", "1"), "-": ("1", BIG), "*": (BIG, "2"), "/": ("3", "0.5"), "//": ("2", "-2", "0"),
             "mod": ("2", "-2"), "rem": ("2", "-2", "0"), "**": ("2", "-1", "64"),
             "<<": ("3", "-1"), ">>": ("1", "70"), "/\\": ("6", "-1"), "\\/": ("5", "0")}
_FUNCTIONS = ("", "", "abs", "floor", "ceiling", "round")


@st.composite
def _numeric_literal(draw, v: str, static: bool) -> str:
    """``f(V op K) cmp value``: symbolically (a percept value) with + - * /,
    statically (a parameter) with every operator; f a built-in function or
    none; numbers big, exact and spelt variously."""
    if draw(st.integers(0, 4)) == 0:
        template = draw(st.sampled_from(STATIC_EXPRS if static else SYMBOLIC_EXPRS))
        expr = template.format(v=v)
    else:
        op = draw(st.sampled_from(["+", "-", "*", "/"] + (["//", "mod", "rem", "**", "<<", ">>", "/\\", "\\/"] if static else [])))
        k = draw(st.sampled_from(_OPERANDS[op]))
        fn = draw(st.sampled_from(_FUNCTIONS))
        inner = f"{v} {op} {k}" if draw(st.booleans()) or op == "**" else f"{k} {op} {v}"
        template = expr = f"{fn}({inner})" if fn else inner
        if not fn and draw(st.integers(0, 3)) == 0:
            expr = template = f"-({inner})"
    op = draw(st.sampled_from(STATIC_CMPS if static else NUMERIC_CMPS))
    # an int expression compared for equality with a non-int can never hold
    # (the checker says so): int values there
    int_valued = template.startswith(("floor", "ceiling", "round")) or any(o in template for o in ("//", "mod", "rem")) \
        or (not static and "/" not in template)
    value = draw(st.sampled_from([x for x in SYMBOLIC_VALUES if "." not in x and "/" not in x] if int_valued and op in
                                 ("=", "\\=", "==", "\\==", "=@") else SYMBOLIC_VALUES))
    if op in ("=", "\\=", "==", "\\==", "=@") or op.startswith("@"):
        value = f"({value})" if " " in value else value
    return f"{expr} {op} {value}"


@st.composite
def _static_literal(draw, v: str, t: str) -> str:
    """Terms and comparisons on a parameter's (static) value of enumeration t."""
    other = draw(st.sampled_from(TYPES[t]))
    eq = draw(st.sampled_from(["=", "\\="]))
    kind = draw(st.sampled_from(["order", "order", "order", "identity", "identity", "tuple", "compound", "concat", "length",
                                 "member", "string"]))
    if kind == "order":
        return f"{v} {draw(st.sampled_from(['@<', '@>', '@=<', '@>=']))} {other}"
    if kind == "identity":
        return f"{v} {draw(st.sampled_from(IDENTITY))} {other}"
    if kind == "tuple":
        return f"({v}, {other}) {eq} ({TYPES[t][0]}, {other})"
    if kind == "compound":
        return f"f({v}) {eq} f({other})"
    if kind == "concat":
        return f"{v} in [{TYPES[t][0]}] <> [{other}]"
    if kind == "length":
        return f"#[{v}, {other}] {draw(st.sampled_from(['=', '=:=']))} {draw(st.sampled_from(['2', '1']))}"
    if kind == "member":
        return f"member({v}, [{other}])"
    return f"\"{v}\" \\= \"{other}\""


@st.composite
def _literal(draw, scope: _Scope, parts: _Parts) -> str:
    percepts = parts.percepts
    kinds = ["percept", "percept", "not"]
    typed = [t for t in ("c", "d") if scope.of_type(t)]
    if typed:
        kinds += ["compare", "bind", "in"]
    unary = [p for p in percepts if PERCEPTS[p] == ("c",)]
    if unary:
        kinds += ["exists", "not exists", "forall", "once", "once"]
    if parts.relation:
        kinds += ["rel", "not rel"] * 2
    if parts.chain:
        kinds += ["chain", "not chain"]
    if parts.pick:
        kinds += ["pick", "not pick"] * 3
    if parts.unbound_negation and unary:
        kinds += ["unbound not"] * 4
    if scope.of_type("n") or scope.of_type("num"):
        kinds += ["arith"] * 6
    if "m" in percepts:
        kinds += ["exists arith"]
    if any(scope.of_type(t) and v in scope.static for t in ("c", "d") for v in scope.of_type(t)):
        kinds += ["static"] * 3
    if scope.of_type("num") and draw(st.integers(0, 9)) < 8:
        kinds = ["arith"]  # calc(K) is there for its arithmetic
    elif draw(st.integers(0, 29)) == 0:
        return "false"
    kind = draw(st.sampled_from(kinds))
    if kind in ("rel", "not rel"):
        arg = _bind_new([draw(_arg(scope, "c", may_bind=(kind == "rel"), anonymous=False))], scope)[0]
        return f"ok({arg})" if kind == "rel" else f"not ok({arg})"
    if kind in ("chain", "not chain"):
        arg = draw(_arg(scope, "c", may_bind=False, anonymous=False))
        return f"chain({arg})" if kind == "chain" else f"not chain({arg})"
    if kind in ("pick", "not pick"):
        # a fun whose guard has several solutions: the runtime takes the first
        arg = draw(_arg(scope, "c", may_bind=False, anonymous=False))
        return f"pick() = {arg}" if kind == "pick" else f"not pick() = {arg}"
    if kind == "unbound not":
        # negation of a goal left unbound: the runtime stops (issue 9 I)
        return f"not {draw(st.sampled_from(unary))}(W)"
    if kind in ("exists", "not exists"):
        p = draw(st.sampled_from(unary))
        if kind == "exists":
            return f"(exists W {p}(W))"
        return f"not exists W {p}(W)"
    if kind == "forall":
        a = draw(st.sampled_from(unary))
        b = draw(st.sampled_from([u for u in unary if u != a] or unary))
        return f"forall W ({a}(W) => {b}(W))"
    if kind == "once":
        # once commits to the first solution; its variables are not used later
        a = draw(st.sampled_from(unary))
        scope.fresh += 1
        o = f"O{scope.fresh}"
        if draw(st.booleans()):
            return f"once {a}({o})"
        b = draw(st.sampled_from(unary))
        return f"once ({a}({o}) & not {b}({o}))"
    if kind == "arith":
        v = draw(st.sampled_from(scope.of_type("n") + scope.of_type("num")))
        return draw(_numeric_literal(v, static=v in scope.static))
    if kind == "exists arith":
        return f"(exists N (m(N) & {draw(_numeric_literal('N', static=False))}))"
    if kind == "static":
        v = draw(st.sampled_from([v for t in ("c", "d") for v in scope.of_type(t) if v in scope.static]))
        return draw(_static_literal(v, scope.bound[v]))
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
    if parts.fun and t == "c" and draw(st.booleans()):
        left = f"flip({left})"  # a function in a guard: its first matching rule
    return f"{left} {op} {right}"


@st.composite
def _guard(draw, scope: _Scope, parts: _Parts, last: bool) -> str:
    if last and draw(st.integers(0, 9)) < 7:
        return "true"
    n = draw(st.integers(1, 2))
    text = " & ".join(draw(_literal(scope, parts)) for _ in range(n))
    # a rule line opening with '(' would continue the action of the line before
    return f"true & {text}" if text.startswith("(") else text


@st.composite
def _relation(draw, percepts: tuple[str, ...], committed: bool) -> str:
    """``rel ok(?c)``: facts and rules over percepts (non-recursive); with
    ``committed``, some rules are ``head :: guard <= body`` (once the guard
    has a solution no later rule is tried)."""
    lines = ["rel ok(?c)"]
    for value in TYPES["c"]:
        if draw(st.booleans()):
            lines.append(f"ok({value})")
    binders = [f"{p}(U{', _' * (len(PERCEPTS[p]) - 1)})" for p in percepts if PERCEPTS[p][:1] == ("c",)]
    binders += [f"U = {v}" for v in TYPES["c"]]
    parts = _Parts(percepts)
    for _ in range(draw(st.integers(0 if len(lines) > 1 else 1, 2))):
        # the argument is an output (?): the body's first literal binds U
        scope = _Scope({"U": "c"})
        scope.static = set()
        body = draw(st.sampled_from(binders))
        if committed and draw(st.booleans()):
            rest = draw(_literal(scope, parts)) if draw(st.integers(0, 2)) else "false"
            lines.append(f"ok(U) :: {body} <= {rest}")
            continue
        if draw(st.booleans()):
            body += " & " + draw(_literal(scope, parts))
        lines.append(f"ok(U) <= {body}")
    return "\n".join(lines)


@st.composite
def _chain(draw, percepts: tuple[str, ...]) -> str:
    """``rel chain(!c)``, recursive: chain(a) holds when chain(b) does."""
    unary = [p for p in percepts if PERCEPTS[p][:1] == ("c",)]
    base = draw(st.sampled_from([f"{p}(X{', _' * (len(PERCEPTS[p]) - 1)})" for p in unary] or ["X = b"]))
    step = draw(st.sampled_from(["X = a & chain(b)", "X \\= b & chain(b)", "X = a & not chain(b)"]))
    rules = [f"chain(X) <= {base}", f"chain(X) <= {step}"]
    if draw(st.booleans()):
        rules.reverse()
    return "\n".join(["rel chain(!c)"] + rules)


@st.composite
def _action(draw, scope: _Scope, actions: tuple[str, ...], callees: list[str], fun: bool = False,
            spelling: bool = True) -> str:
    kinds = ["empty", "prims", "prims"] + (["call", "call"] if callees else [])
    kind = draw(st.sampled_from(kinds))
    if kind == "empty":
        return "()"

    def arg(t: str) -> str:
        if t == "num":
            ns = scope.of_type("n") + scope.of_type("num")
            return draw(st.sampled_from(ns + ["1", "1.0", "0.5"]))
        a = draw(_arg(scope, t, may_bind=False, anonymous=False))
        # the runtime evaluates a function call in an action
        return f"flip({a})" if fun and t == "c" and draw(st.booleans()) else a

    if kind == "call":
        callee = draw(st.sampled_from(callees))
        if callee == "calc":
            # one call value, spelt differently by different rules
            ns = scope.of_type("n")
            return f"calc({draw(st.sampled_from(ns + (['1', '1.0', '2', '2.0'] if spelling else ['1', '2'])))})"
        return f"{callee}({arg('c')})"
    chosen = draw(st.lists(st.sampled_from(actions), min_size=1, max_size=2, unique=True))
    items = []
    for name in chosen:
        items.append(f"{name}({', '.join(arg(t) for t in ACTIONS[name][1])})")
    return ", ".join(items)


# a total function on c (the catch-all rule covers unnamed values of an open c)
FLIP = "fun flip(c) -> c\nflip(a) -> b\nflip(X) :: X \\= a -> a"
# a function whose guard has several solutions: the runtime takes the first
PICK = "fun pick() -> c\npick() :: {p}(Y) -> Y\npick() -> a"


@st.composite
def _procedure(draw, name: str, param: str, ptype: str, n_rules: int, parts: _Parts, actions, callees,
               history: bool = False, spelling: bool = True) -> str:
    lines = [f"{name}({param}) {{"]
    for j in range(n_rules):
        scope = _Scope({param: ptype})
        guard = draw(_guard(scope, parts, last=(j == n_rules - 1)))
        action = draw(_action(scope, actions, callees, parts.fun, spelling))
        keep = ""
        if history and j < n_rules - 1 and guard != "true" and draw(st.booleans()):
            # the rule stays active while the condition holds (the same bindings)
            name = draw(st.sampled_from(parts.percepts))
            args = [draw(_arg(scope, t, may_bind=False)) for t in PERCEPTS[name]]
            cond = f"{draw(st.sampled_from(['', 'not ']))}{name}({', '.join(args)})"
            keep = f" {draw(st.sampled_from(['commit_while', 'or_while']))} {cond}"
        lines.append(f"    {guard}{keep} ~> {action}")
    lines.append("}")
    return "\n".join(lines)


# -------------------------------------------------------------- formulas


def _value(spec: TheorySpec, t: str, k: int) -> str:
    values = TYPES[t] + ((OPEN_VALUE,) if t == "c" and spec.open_c else ())
    return str(values[k % len(values)])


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
        atoms.append(f"bel {p}({', '.join(str(TYPES[t][0]) for t in ts)})")
        if ts:
            atoms.append(f"(exists Z. bel {p}({', '.join(['Z'] + ['_'] * (len(ts) - 1))}))")
            atoms.append(f"(exists Z: {ts[0]}. bel {p}({', '.join(['Z'] + ['_'] * (len(ts) - 1))}))")
        if ts and ts[0] == "c" and "open_value" in spec.features:
            atoms.append(f"bel {p}({', '.join([OPEN_VALUE] + ['_'] * (len(ts) - 1))})")
        if ts == ("n",):
            atoms += [f"bel ({p}(N) & N =:= 1.0)", f"bel ({p}(N) & N > 1/2)"]
            atoms += [f"bel {p}(1)"] if "spelling" not in spec.features else [f"bel ({p}(N) & N = 6/6)"]
    if spec.relation:
        atoms += ["bel ok(a)", "(exists Z. bel ok(Z))"]
    for a in spec.actions:
        ts = ACTIONS[a][1]
        if ts[0] == "num":
            atoms += [f"do {a}(1)", f"do {a}(0.5)"] + ([f"do {a}(1.0)"] if "spelling" in spec.features else [])
            continue
        atoms.append(f"do {a}({TYPES[ts[0]][-1]})")
        atoms.append(f"(exists Z. do {a}(Z))")
        atoms.append(f"(forall Z: {ts[0]}. not do {a}(Z))")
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
    quant = draw(st.sampled_from(["exists", "forall"] if "open_exists" in spec.features or not spec.open_c else ["forall"]))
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
            one_point = [f"forall Z{draw(st.sampled_from(['', ': ' + ENV[e]]))}. do {a}(Z) |- {e} = Z"
                         for a in spec.actions for e in spec.env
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


#: optional parts a theory may have; ``theory_specs(without=...)`` leaves some out
FEATURES = ("relation", "committed", "chain", "fun", "pick", "calc", "spelling", "history", "unbound_negation", "open",
            "open_value", "open_exists")


@st.composite
def theory_specs(draw, without: frozenset[str] = frozenset()) -> TheorySpec:
    def feature(name: str, one_in: int) -> bool:
        return name not in without and draw(st.integers(0, one_in - 1)) == 0

    types = ["c", "d"] if draw(st.booleans()) else ["c"]
    # now and then c is open (a | b | ...): the runtime accepts other atoms,
    # and brute force tries one of them (z) in percepts and the environment
    open_c = feature("open", 4)
    numeric = feature("calc", 2)
    if numeric:
        types.append("n")
    usable = [p for p in PERCEPTS if all(t in types for t in PERCEPTS[p]) and p != "m"]
    # at most three ground percept instances (four with m), so that stores are few
    while True:
        percepts = list(draw(st.lists(st.sampled_from(usable), min_size=0 if numeric else 1, max_size=2, unique=True)))
        if numeric:
            percepts.append("m")
        if sum(_instances(p, open_c) for p in percepts) <= (4 if numeric else 3) and percepts:
            break
    percepts = tuple(sorted(percepts, key=lambda p: list(PERCEPTS).index(p)))
    acts = [a for a in ACTIONS if all(t in types for t in ACTIONS[a][1]) and a != "show"]
    actions = list(draw(st.lists(st.sampled_from(acts), min_size=1, max_size=2, unique=True)))
    if numeric:
        actions.append("show")
    actions = tuple(sorted(actions))
    env = tuple(sorted(draw(st.lists(st.sampled_from(list(ENV)), min_size=1, max_size=2, unique=True))))
    with_sub = draw(st.booleans())
    n_main = draw(st.integers(2, 3))
    n_sub = draw(st.integers(1, 2)) if with_sub else 0
    n_calc = 2 if numeric else 0
    task_arg = draw(st.sampled_from(TYPES["c"]))
    rules = {"main": n_main}
    calls = [f"main({task_arg})"]
    if with_sub:
        rules["sub"] = n_sub
        calls += ["sub(a)", "sub(b)"]
    if numeric:
        rules["calc"] = n_calc
        calls += ["calc(1)", "calc(0)"] + (["calc(1.0)"] if "spelling" not in without else [])
    spec = TheorySpec("", tuple(types), percepts, actions, env, rules, f"main({task_arg})", tuple(calls), open_c=open_c)
    unary = [p for p in percepts if PERCEPTS[p][:1] == ("c",)]
    parts = _Parts(percepts, relation=feature("relation", 3), fun=feature("fun", 3),
                   pick=bool(unary) and feature("pick", 5), chain=feature("chain", 5),
                   unbound_negation=feature("unbound_negation", 8))
    committed = parts.relation and feature("committed", 2)
    history = feature("history", 4)
    spec.relation = parts.relation
    spelling = numeric and "spelling" not in without
    spec.features = {name for name, on in [("spelling", spelling), ("open_value", open_c and "open_value" not in without),
                                           ("open_exists", open_c and "open_exists" not in without),("relation", parts.relation), ("committed", committed), ("chain", parts.chain),
                                           ("fun", parts.fun), ("pick", parts.pick), ("calc", numeric), ("history", history),
                                           ("unbound_negation", parts.unbound_negation), ("open", open_c)] if on}

    lines = ["% generated by tests/encode/finite_theories.py"]
    for t in types:
        if t == "n":
            lines.append("def n ::= 0 .. 2")
        else:
            lines.append(f"def {t} ::= {' | '.join(TYPES[t])}{' | ...' if t == 'c' and open_c else ''}")
    lines.append("percept " + ", ".join(f"{p}({', '.join(PERCEPTS[p])})" for p in percepts))
    for kw in ("durative", "discrete"):
        mine = [a for a in actions if ACTIONS[a][0] == kw]
        if mine:
            lines.append(f"{kw} " + ", ".join(f"{a}({', '.join(ACTIONS[a][1])})" for a in mine))
    if parts.relation:
        lines.append(draw(_relation(percepts, committed)))
    if parts.chain:
        lines.append(draw(_chain(percepts)))
    if parts.fun:
        lines.append(FLIP)
    if parts.pick:
        lines.append(PICK.format(p=draw(st.sampled_from(unary))))
    callees = (["sub"] if with_sub else []) + (["calc"] if numeric else [])
    lines.append("tel main(c)")
    lines.append(draw(_procedure("main", "X", "c", n_main, parts, actions, callees, history, spelling)))
    if with_sub:
        lines.append("tel sub(c)")
        lines.append(draw(_procedure("sub", "Y", "c", n_sub, parts, actions, [], history)))
    if numeric:
        lines.append("tel calc(num)")
        lines.append(draw(_procedure("calc", "K", "num", n_calc, parts, actions, [], history)))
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


#: Parts of the generator that find encoder bugs not yet fixed.  The
#: differential tests draw theories without them; each has a fixed case (the
#: smallest failing theory, a strict xfail in test_trace_differential.py) that
#: starts to pass when the encoder is fixed: then delete the entry here.  The
#: six that issue 9's generator found (D, E, F, I, H in init, ∃ over an open
#: enumeration) are fixed, and their fixed cases are plain tests.
KNOWN_BUGS: dict[str, str] = {}
