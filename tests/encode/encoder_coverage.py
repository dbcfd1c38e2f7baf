"""What the encoder handles, and what the differential generator draws.

*Handled*, read from the source of ``tr_proofs/encode/*.py`` with :mod:`ast`:

* the node kinds: the classes of :mod:`tr_proofs.lang.ast` that some
  ``isinstance(x, A.Kind)`` dispatches on, except where every such test only
  leads to ``raise UnsupportedError`` (a refusal is not an encoding);
* the built-in names: the operators of the grammar (comparisons, ``+ - * /
  // mod rem ** <> #``, ``in``) and the built-in functions and relations of
  the runtime, wherever the encoder's code names them as a plain string
  constant (not inside an error message, not in a test whose branch only
  refuses).

*Drawn*: the same node kinds and names found by walking the syntax trees of
generated theories (their programs, assumptions and init) and properties.
"""

from __future__ import annotations

import ast
import dataclasses
import re
from pathlib import Path
from typing import Iterable

from tr_proofs.lang import ast as A
from tr_proofs.runtime.solve import _ARITHMETIC, BUILTIN_FUNCTIONS

REPO = Path(__file__).resolve().parents[2]
ENCODE = REPO / "tr_proofs" / "encode"
GRAMMAR = REPO / "tr_proofs" / "syntax" / "teleor.lark"

# operator rules of the grammar whose strings are built-in names
_OPERATOR_RULES = ("test_op", "concat_op", "add_op", "mul_op", "pow_op")


def builtin_names() -> set[str]:
    """Every operator and built-in function or relation name a guard may use."""
    names = {"in", "#", "true", "false", "member"}
    text = GRAMMAR.read_text()
    for rule in _OPERATOR_RULES:
        m = re.search(rf"^!{rule}:(.*)$", text, re.M)
        if m is None:
            raise AssertionError(f"the grammar has no rule {rule}")
        names |= {s.encode().decode("unicode_escape") for s in re.findall(r'"((?:[^"\\]|\\.)*)"', m.group(1))}
    names |= {name for name, _ in BUILTIN_FUNCTIONS}
    return names


def _refuses(body: list[ast.stmt]) -> bool:
    """The branch does nothing but raise UnsupportedError."""
    if len(body) != 1 or not isinstance(body[0], ast.Raise) or body[0].exc is None:
        return False
    exc = body[0].exc
    return isinstance(exc, ast.Call) and getattr(exc.func, "id", getattr(exc.func, "attr", "")) == "UnsupportedError"


def _isinstance_kinds(node: ast.AST) -> Iterable[str]:
    for call in ast.walk(node):
        if isinstance(call, ast.Call) and getattr(call.func, "id", None) == "isinstance" and len(call.args) == 2:
            spec = call.args[1]
            for elt in spec.elts if isinstance(spec, ast.Tuple) else [spec]:
                if isinstance(elt, ast.Attribute) and isinstance(elt.value, ast.Name) and elt.value.id == "A":
                    yield elt.attr
            # `A.Compound | A.Atom`
            if isinstance(spec, ast.BinOp):
                for part in ast.walk(spec):
                    if isinstance(part, ast.Attribute) and isinstance(part.value, ast.Name) and part.value.id == "A":
                        yield part.attr


def _constants(node: ast.AST, skip: set[int]) -> Iterable[str]:
    for sub in ast.walk(node):
        if id(sub) in skip:
            continue
        if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
            yield sub.value


def encoder_constructs() -> tuple[set[str], set[str]]:
    """(node kinds, built-in names) that the encoder handles."""
    universe = builtin_names()
    kinds_seen: set[str] = set()
    kinds_refused_only: dict[str, bool] = {}
    names: set[str] = set()
    for path in sorted(ENCODE.glob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        skip: set[int] = set()
        for node in ast.walk(tree):
            # error messages and docstrings name constructs without handling them
            if isinstance(node, ast.JoinedStr):
                skip |= {id(n) for n in ast.walk(node)}
            if isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", "")) in (
                    "UnsupportedError", "InternalError", "SoundnessError"):
                skip |= {id(n) for n in ast.walk(node)}
            if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.Module)) and node.body and \
                    isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant):
                skip.add(id(node.body[0].value))
            if isinstance(node, ast.If) and _refuses(node.body):
                skip |= {id(n) for n in ast.walk(node.test)}
                for kind in _isinstance_kinds(node.test):
                    kinds_refused_only.setdefault(kind, True)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "isinstance":
                for kind in _isinstance_kinds(node):
                    kinds_seen.add(kind)
                    kinds_refused_only[kind] = False
        names |= {c for c in _constants(tree, skip) if c in universe}
        if path.name == "symbolic.py" and "ctx.binop" in path.read_text():
            # static arithmetic is the runtime's own (symbolic._by_the_runtime):
            # every operator the runtime computes is handled on static values
            names |= set(_ARITHMETIC) & universe
    kinds = {k for k in kinds_seen | set(kinds_refused_only) if not kinds_refused_only.get(k, False)}
    kinds = {k for k in kinds if isinstance(getattr(A, k, None), type) and k not in _ABSTRACT and k not in NOT_ENCODED}
    return kinds, names


# base classes: a node is always one of their subclasses
_ABSTRACT = {name for name, cls in vars(A).items() if isinstance(cls, type) and
             any(other is not cls and issubclass(other, cls) for other in vars(A).values() if isinstance(other, type))}

#: kinds the encoder's helpers walk (renaming, free variables) but its
#: evaluation refuses: a guard with one is "not encoded"
NOT_ENCODED = {
    "TypeTest": "symbolic.Evaluator._solve refuses type(...) tests; rename_cond and condition_vars only walk them",
    "OpaqueCondition": "symbolic.Evaluator._solve refuses it; program._uses only asks whether it may mention a variable",
    "Apply": "a higher-order call: refused as a query (symbolic._query) and in actions (program); "
             "symbolic._evaluable only tests for it so that it is never unified as data",
    "SetTerm": "refused in actions (program) and never a pattern (symbolic._evaluable): sets are not encoded",
    "Comprehension": "refused in actions (program) and never a pattern (symbolic._evaluable): set comprehensions are not encoded",
}

#: kinds the encoder handles that no loadable generated theory can have, and why
NOT_DRAWN = {
    "MacroType": "a type alias (def place ::= c): the loader types place apart from c ('comparison of place with c', "
                 "'a is not a value of type place'), so a theory using one does not load",
}


def sample_cases(n: int, seed: int, without: frozenset[str] = frozenset()) -> list[tuple[object, str]]:
    """``n`` (theory spec, property text) pairs drawn with a fixed seed
    (``without``: parts of the generator left out)."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as fixed_seed
    from hypothesis import strategies as st

    from finite_theories import properties, theory_specs

    out: list[tuple[object, str]] = []

    @fixed_seed(seed)
    @settings(max_examples=n, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(st.data())
    def draw(data):
        spec = data.draw(theory_specs(without=without))
        out.append((spec, data.draw(properties(spec))))

    draw()
    return out


def case_trees(cases) -> list[object]:
    """The syntax trees of the cases: each theory module and property."""
    from tr_proofs.syntax.parser import parse_formula, parse_theory_text

    trees: list[object] = []
    for spec, prop in cases:
        trees.append(parse_theory_text(spec.text, "<generated>"))
        trees.append(parse_formula(prop, "<property>"))
    return trees


# ------------------------------------------------------------- generated


def drawn_constructs(trees: Iterable[object]) -> tuple[set[str], set[str]]:
    """(node kinds, built-in names) in the given syntax trees: every
    dataclass node reached through fields, tuples and lists."""
    kinds: set[str] = set()
    names: set[str] = set()
    universe = builtin_names()
    stack = list(trees)
    seen: set[int] = set()
    while stack:
        x = stack.pop()
        if isinstance(x, (list, tuple)):
            stack.extend(x)
            continue
        if not dataclasses.is_dataclass(x) or isinstance(x, type) or id(x) in seen:
            continue
        seen.add(id(x))
        cls = type(x).__name__
        if getattr(A, cls, None) is type(x):
            kinds.add(cls)
        for attr in ("op", "functor"):
            v = getattr(x, attr, None)
            if isinstance(v, str) and v in universe:
                names.add(v)
        if isinstance(x, A.Truth):
            names.add("true" if x.value else "false")
        if isinstance(x, A.Query) and isinstance(x.term, (A.Compound, A.Atom)):
            name = x.term.functor if isinstance(x.term, A.Compound) else x.term.name
            if name in universe:
                names.add(name)
        for f in dataclasses.fields(x):
            stack.append(getattr(x, f.name))
    return kinds, names
