"""Terms at run time: bindings with a trail, dereferencing, unification, renaming.

The solver works on the AST's own term nodes (:mod:`tr_proofs.lang.ast`).  A
variable is bound by name in a :class:`Bindings` table; every binding is
recorded on a trail so that backtracking undoes it (``undo(mark)``).

Value equality, used by unification, ``==``, ``do`` facts and control actions:

* numbers are exact rationals compared by value (``3`` and ``3.0`` are equal);
* the atom ``a`` and the zero-argument compound ``a()`` are the same term
  (QuLog writes percepts such as ``holding()`` both ways);
* lists are compared element by element whatever their spelling
  (``[a, b]``, ``[a,..[b]]``, ``[a | [b]]``).

>>> from tr_proofs.lang.ast import Num
>>> same_value(Num.of(3), Num.of("3.0"))
True

Rule variables are renamed apart before each use: a named variable ``X`` of a
rule used for the n-th time becomes ``X#n`` and each anonymous ``_`` a fresh
``_#k``.  ``#`` cannot occur in a source variable, so renamed variables never
meet the caller's; :func:`display_name` turns them back for messages.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Iterable, Iterator, Optional

from ..lang import ast as A

EMPTY_LIST = A.ListTerm((), None)


class Bindings:
    """Variable name -> term, with a trail for backtracking."""

    __slots__ = ("values", "trail")

    def __init__(self, initial: Optional[dict[str, A.Term]] = None):
        self.values: dict[str, A.Term] = dict(initial or {})
        self.trail: list[str] = []

    def bind(self, name: str, term: A.Term) -> None:
        self.values[name] = term
        self.trail.append(name)

    def mark(self) -> int:
        return len(self.trail)

    def undo(self, mark: int) -> None:
        trail, values = self.trail, self.values
        while len(trail) > mark:
            del values[trail.pop()]


def deref(t: A.Term, b: Bindings) -> A.Term:
    values = b.values
    while isinstance(t, A.Var) and t.name in values:
        t = values[t.name]
    return t


def list_parts(t: A.Term, b: Bindings) -> tuple[list[A.Term], Optional[A.Term]]:
    """The known elements of a list and what follows them: ``None`` for a
    closed (proper) list, otherwise the unbound tail variable or the non-list
    term found in tail position."""
    items: list[A.Term] = []
    t = deref(t, b)
    while isinstance(t, A.ListTerm):
        items.extend(t.items)
        if t.tail is None:
            return items, None
        t = deref(t.tail, b)
    return items, t


def proper_list(t: A.Term, b: Bindings) -> Optional[list[A.Term]]:
    """The elements of ``t`` if it is a closed list, else None."""
    items, rest = list_parts(t, b)
    if rest is None:
        return items
    return None


def make_list(items: Iterable[A.Term], tail: Optional[A.Term] = None) -> A.ListTerm:
    items = tuple(items)
    if tail is not None and isinstance(tail, A.ListTerm):
        return A.ListTerm(items + tail.items, tail.tail)
    return A.ListTerm(items, tail)


def resolve(t: A.Term, b: Bindings) -> A.Term:
    """``t`` with every bound variable replaced by its value (lists flattened)."""
    t = deref(t, b)
    if isinstance(t, (A.Var, A.Atom, A.Num, A.Str)):
        return t
    if isinstance(t, A.Compound):
        if not t.args:
            return t
        return A.Compound(t.functor, tuple(resolve(a, b) for a in t.args), span=t.span)
    if isinstance(t, A.ListTerm):
        items, rest = list_parts(t, b)
        new_items = tuple(resolve(x, b) for x in items)
        if rest is None:
            return A.ListTerm(new_items, None, span=t.span)
        return A.ListTerm(new_items, resolve(rest, b), span=t.span) if new_items else resolve(rest, b)
    if isinstance(t, A.TupleTerm):
        return A.TupleTerm(tuple(resolve(a, b) for a in t.items), span=t.span)
    if isinstance(t, A.SetTerm):
        return A.SetTerm(tuple(resolve(a, b) for a in t.items), span=t.span)
    if isinstance(t, A.BinOp):
        return A.BinOp(t.op, resolve(t.left, b), resolve(t.right, b), span=t.span)
    if isinstance(t, A.UnOp):
        return A.UnOp(t.op, resolve(t.arg, b), span=t.span)
    if isinstance(t, A.Apply):
        return A.Apply(resolve(t.fn, b), tuple(resolve(a, b) for a in t.args), span=t.span)
    if isinstance(t, A.AgentHandle):
        return A.AgentHandle(
            resolve(t.name, b),
            None if t.thread is None else resolve(t.thread, b),
            None if t.host is None else resolve(t.host, b),
            span=t.span,
        )
    return t


def substitute(t: A.Term, values: dict[str, A.Term]) -> A.Term:
    """``t`` with the variables named in ``values`` replaced (one level of a
    binding dict such as a firing's)."""
    return resolve(t, Bindings(values))


def is_ground(t: A.Term, b: Optional[Bindings] = None) -> bool:
    if b is not None:
        t = resolve(t, b)
    return _ground(t)


def _ground(t: A.Term) -> bool:
    if isinstance(t, A.Var):
        return False
    if isinstance(t, (A.Atom, A.Num, A.Str)):
        return True
    if isinstance(t, A.Compound):
        return all(_ground(a) for a in t.args)
    if isinstance(t, (A.TupleTerm, A.SetTerm)):
        return all(_ground(a) for a in t.items)
    if isinstance(t, A.ListTerm):
        return all(_ground(a) for a in t.items) and (t.tail is None or _ground(t.tail))
    if isinstance(t, A.BinOp):
        return _ground(t.left) and _ground(t.right)
    if isinstance(t, A.UnOp):
        return _ground(t.arg)
    if isinstance(t, A.AgentHandle):
        return all(_ground(p) for p in (t.name, t.thread, t.host) if p is not None)
    if isinstance(t, A.Apply):
        return _ground(t.fn) and all(_ground(a) for a in t.args)
    return False


# ------------------------------------------------------------------ unification


def unify(x: A.Term, y: A.Term, b: Bindings) -> bool:
    """Unify ``x`` and ``y``, binding variables in ``b`` (no occurs check, as in
    Prolog).  On failure some bindings may have been made: the caller undoes
    them to its mark."""
    x = deref(x, b)
    y = deref(y, b)
    if x is y:
        return True
    if isinstance(x, A.Var):
        if isinstance(y, A.Var) and y.name == x.name:
            return True
        b.bind(x.name, y)
        return True
    if isinstance(y, A.Var):
        b.bind(y.name, x)
        return True
    if isinstance(x, A.Num):
        return isinstance(y, A.Num) and x.value == y.value
    if isinstance(x, A.Atom) or (isinstance(x, A.Compound) and not x.args):
        return _atom_name(y) == (x.name if isinstance(x, A.Atom) else x.functor)
    if isinstance(x, A.Str):
        return isinstance(y, A.Str) and x.value == y.value
    if isinstance(x, A.Compound):
        if not isinstance(y, A.Compound) or y.functor != x.functor or len(y.args) != len(x.args):
            return False
        return all(unify(p, q, b) for p, q in zip(x.args, y.args))
    if isinstance(x, A.ListTerm):
        return isinstance(y, A.ListTerm) and _unify_lists(x, y, b)
    if isinstance(x, A.TupleTerm):
        if not isinstance(y, A.TupleTerm) or len(x.items) != len(y.items):
            return False
        return all(unify(p, q, b) for p, q in zip(x.items, y.items))
    if isinstance(x, A.SetTerm):
        return isinstance(y, A.SetTerm) and set_key(x, b) == set_key(y, b)
    if isinstance(x, A.AgentHandle):
        if not isinstance(y, A.AgentHandle):
            return False
        for p, q in ((x.name, y.name), (x.thread, y.thread), (x.host, y.host)):
            if (p is None) != (q is None):
                return False
            if p is not None and not unify(p, q, b):
                return False
        return True
    return x == y


def _atom_name(t: A.Term) -> Optional[str]:
    if isinstance(t, A.Atom):
        return t.name
    if isinstance(t, A.Compound) and not t.args:
        return t.functor
    return None


def _unify_lists(x: A.Term, y: A.Term, b: Bindings) -> bool:
    # Both spines are walked in full (following bound tails) without recursion,
    # so long lists cost no stack.
    xs, xt = list_parts(x, b)
    ys, yt = list_parts(y, b)
    n = min(len(xs), len(ys))
    for k in range(n):
        if not unify(xs[k], ys[k], b):
            return False
    xr, yr = xs[n:], ys[n:]
    if not xr and not yr:
        if xt is None and yt is None:
            return True
        if xt is None:
            return unify(yt, EMPTY_LIST, b)
        if yt is None:
            return unify(xt, EMPTY_LIST, b)
        return unify(xt, yt, b)
    if not xr:
        # x has run out of known elements, y has more
        return xt is not None and unify(xt, A.ListTerm(tuple(yr), yt), b)
    return yt is not None and unify(yt, A.ListTerm(tuple(xr), xt), b)


# ------------------------------------------------------------- value equality


def term_key(t: A.Term, b: Optional[Bindings] = None) -> tuple:
    """A hashable key that is equal for terms equal by value (see the module
    docstring); unbound variables key by name."""
    if b is not None:
        t = deref(t, b)
    if isinstance(t, A.Num):
        return ("n", t.value)
    if isinstance(t, A.Atom):
        return ("a", t.name)
    if isinstance(t, A.Str):
        return ("s", t.value)
    if isinstance(t, A.Var):
        return ("v", t.name)
    if isinstance(t, A.Compound):
        if not t.args:
            return ("a", t.functor)
        return ("c", t.functor, tuple(term_key(a, b) for a in t.args))
    if isinstance(t, A.ListTerm):
        bb = b or Bindings()
        items, rest = list_parts(t, bb)
        return ("l", tuple(term_key(a, b) for a in items), None if rest is None else term_key(rest, b))
    if isinstance(t, A.TupleTerm):
        return ("t", tuple(term_key(a, b) for a in t.items))
    if isinstance(t, A.SetTerm):
        return ("set", tuple(sorted(set(term_key(a, b) for a in t.items), key=repr)))
    if isinstance(t, A.AgentHandle):
        return ("h",) + tuple(None if p is None else term_key(p, b) for p in (t.name, t.thread, t.host))
    if isinstance(t, A.BinOp):
        return ("op", t.op, term_key(t.left, b), term_key(t.right, b))
    if isinstance(t, A.UnOp):
        return ("uop", t.op, term_key(t.arg, b))
    return ("?", repr(t))


def set_key(t: A.SetTerm, b: Bindings) -> frozenset:
    return frozenset(term_key(resolve(a, b)) for a in t.items)


def same_value(x: A.Term, y: A.Term) -> bool:
    return term_key(x) == term_key(y)


def variant(x: A.Term, y: A.Term, b: Bindings) -> bool:
    """``x =@ y``: equal up to a consistent renaming of variables."""
    left: dict[str, str] = {}
    right: dict[str, str] = {}

    def walk(p: A.Term, q: A.Term) -> bool:
        p, q = deref(p, b), deref(q, b)
        if isinstance(p, A.Var) or isinstance(q, A.Var):
            if not (isinstance(p, A.Var) and isinstance(q, A.Var)):
                return False
            if left.setdefault(p.name, q.name) != q.name or right.setdefault(q.name, p.name) != p.name:
                return False
            return True
        if isinstance(p, A.Compound) and isinstance(q, A.Compound) and p.args:
            return p.functor == q.functor and len(p.args) == len(q.args) and all(walk(s, t) for s, t in zip(p.args, q.args))
        if isinstance(p, A.ListTerm) and isinstance(q, A.ListTerm):
            pi, pr = list_parts(p, b)
            qi, qr = list_parts(q, b)
            if len(pi) != len(qi) or (pr is None) != (qr is None):
                return False
            return all(walk(s, t) for s, t in zip(pi, qi)) and (pr is None or walk(pr, qr))
        if isinstance(p, A.TupleTerm) and isinstance(q, A.TupleTerm):
            return len(p.items) == len(q.items) and all(walk(s, t) for s, t in zip(p.items, q.items))
        return term_key(p) == term_key(q)

    return walk(x, y)


# ------------------------------------------------------------ standard order


def order_key(t: A.Term, b: Bindings) -> tuple:
    """The manual's standard order of terms (Comparison of Terms): variables,
    numbers by value, atoms, strings, compounds by arity then functor then
    arguments, sets, lists.  Tuples sort with compounds, as ``''(a, b)``."""
    t = deref(t, b)
    if isinstance(t, A.Var):
        return (0, t.name)
    if isinstance(t, A.Num):
        return (1, t.value)
    if isinstance(t, A.Atom):
        return (2, t.name)
    if isinstance(t, A.Compound) and not t.args:
        return (2, t.functor)
    if isinstance(t, A.Str):
        return (3, t.value)
    if isinstance(t, A.Compound):
        return (4, len(t.args), t.functor, tuple(order_key(a, b) for a in t.args))
    if isinstance(t, A.TupleTerm):
        return (4, len(t.items), "", tuple(order_key(a, b) for a in t.items))
    if isinstance(t, A.SetTerm):
        return (5, tuple(sorted(order_key(a, b) for a in t.items)))
    if isinstance(t, A.ListTerm):
        items, rest = list_parts(t, b)
        return (6, tuple(order_key(a, b) for a in items), () if rest is None else order_key(rest, b))
    return (7, repr(t))


# ------------------------------------------------------------------- renaming


class Renamer:
    """Renames the variables of a rule (or a query) apart.

    ``keep`` names stay as they are (the free variables of a top-level query,
    whose bindings the caller wants back); every other named variable ``X``
    becomes ``X#n`` for this renamer's suffix ``n``; each ``_`` becomes a fresh
    ``_#k``.  The variables bound by a quantifier (``exists``, ``forall``,
    ``N of``) are local to it: each quantifier gets its own names
    (``X#n.k``), so two quantifiers over ``X`` in one rule, or a quantified
    ``X`` beside a free ``X``, never share a variable."""

    def __init__(self, suffix: str, fresh: Iterator[int], keep: frozenset[str] = frozenset(),
                 overrides: Optional[dict[str, str]] = None):
        self.suffix = suffix
        self.fresh = fresh
        self.keep = keep
        self.overrides = overrides or {}

    def name(self, name: str) -> str:
        if name == "_":
            return f"_#{next(self.fresh)}"
        renamed = self.overrides.get(name)
        if renamed is not None:
            return renamed
        if name in self.keep:
            return name
        return f"{name}#{self.suffix}"

    def term(self, t: A.Term) -> A.Term:
        if isinstance(t, A.Var):
            return A.Var(self.name(t.name), span=t.span)
        if isinstance(t, (A.Atom, A.Num, A.Str)):
            return t
        if isinstance(t, A.Compound):
            if not t.args:
                return t
            return A.Compound(t.functor, tuple(self.term(a) for a in t.args), span=t.span)
        if isinstance(t, A.ListTerm):
            return A.ListTerm(tuple(self.term(a) for a in t.items), None if t.tail is None else self.term(t.tail),
                              bar=t.bar, span=t.span)
        if isinstance(t, A.TupleTerm):
            return A.TupleTerm(tuple(self.term(a) for a in t.items), span=t.span)
        if isinstance(t, A.SetTerm):
            return A.SetTerm(tuple(self.term(a) for a in t.items), span=t.span)
        if isinstance(t, A.BinOp):
            return A.BinOp(t.op, self.term(t.left), self.term(t.right), span=t.span)
        if isinstance(t, A.UnOp):
            return A.UnOp(t.op, self.term(t.arg), span=t.span)
        if isinstance(t, A.Apply):
            return A.Apply(self.term(t.fn), tuple(self.term(a) for a in t.args), span=t.span)
        if isinstance(t, A.AgentHandle):
            return A.AgentHandle(
                self.term(t.name),
                None if t.thread is None else self.term(t.thread),
                None if t.host is None else self.term(t.host),
                span=t.span,
            )
        if isinstance(t, A.Comprehension):
            return A.Comprehension(t.kind, self.term(t.elem), self.cond(t.cond), span=t.span)
        return t

    def cond(self, c: A.Condition) -> A.Condition:
        if isinstance(c, A.Query):
            return A.Query(self.term(c.term), span=c.span)
        if isinstance(c, A.Comparison):
            return A.Comparison(c.op, self.term(c.left), self.term(c.right), span=c.span)
        if isinstance(c, A.Conj):
            return A.Conj(tuple(self.cond(i) for i in c.items), span=c.span)
        if isinstance(c, A.Negation):
            return A.Negation(self.cond(c.body), span=c.span)
        if isinstance(c, A.Once):
            return A.Once(self.cond(c.body), span=c.span)
        if isinstance(c, A.ExistsCond):
            inner = self.scoped(c.vars)
            return A.ExistsCond(tuple(inner.name(v) for v in c.vars), inner.cond(c.body), span=c.span)
        if isinstance(c, A.ForallCond):
            inner = self.scoped(c.vars)
            return A.ForallCond(
                tuple(inner.name(v) for v in c.vars), inner.cond(c.antecedent), inner.cond(c.consequent), span=c.span
            )
        if isinstance(c, A.NOf):
            inner = self.scoped(c.vars)
            return A.NOf(self.term(c.count), tuple(inner.name(v) for v in c.vars), inner.cond(c.body), span=c.span)
        if isinstance(c, A.TypeTest):
            return A.TypeTest(self.term(c.term), c.type, span=c.span)
        return c

    def scoped(self, local_vars: Iterable[str]) -> "Renamer":
        """The renamer for the body of a quantifier over ``local_vars``."""
        tag = next(self.fresh)
        overrides = dict(self.overrides)
        for v in local_vars:
            if v != "_":
                overrides[v] = f"{v}#{self.suffix}.{tag}"
        return Renamer(self.suffix, self.fresh, self.keep, overrides)


def display_name(name: str) -> str:
    """A renamed variable as the user wrote it: ``X#12`` -> ``X``."""
    base = name.split("#", 1)[0]
    return base or "_"


def display_term(t: A.Term) -> A.Term:
    """``t`` with renamed variables shown by their source names."""
    names = {n: A.Var(display_name(n)) for n in A.term_vars(t) if "#" in n}
    return substitute(t, names) if names else t


def num(value: Fraction, is_int: bool) -> A.Num:
    """A computed number: no source text, printed as a decimal or ``p/q``."""
    return A.Num(Fraction(value), is_int, "")
