"""LTL on a finite trace, one position at a time: formula progression.

A formula is put in negation normal form over *atoms*, its maximal
subformulas without temporal operators (evaluated by the reference semantics,
:mod:`tr_proofs.logic.semantics`).  Reading position p with the atoms'
truth values σ, progression rewrites the formula into what the rest of the
trace must satisfy (Bacchus and Kabanza's rules):

    prog(a, σ)      = a ∈ σ            prog(X φ, σ)   = φ
    prog(G φ, σ)    = prog(φ, σ) ∧ G φ  prog(F φ, σ)   = prog(φ, σ) ∨ F φ
    prog(φ U ψ, σ)  = prog(ψ, σ) ∨ (prog(φ, σ) ∧ φ U ψ)
    prog(φ W ψ, σ)  = prog(ψ, σ) ∨ (prog(φ, σ) ∧ φ W ψ)

with ∧ and ∨ simplified (true, false, duplicates).  The residual is kept as a
set of conjuncts, each with the position its obligation started at.  The
finite-trace reading: a conjunct that progresses to ``false`` is a violation
(no continuation of the trace can satisfy it); one still holding an F or U
when the log ends is a pending eventuality, since its start; X, G and W
obligations left at the end are not (nothing has gone wrong yet).

Formulas are nested tuples, so residuals and transitions are hashed and
cached: for a fixed formula there are finitely many residuals, and a long
trace costs a dictionary look-up per position once they are all seen.

>>> from tr_proofs.syntax.parser import parse_formula
>>> m = Progression.of(parse_formula("G(p => F q)"))
>>> atoms = [print_atom(a) for a in m.atoms]; atoms
['p', 'q']
>>> m.read(0b01, (0, 1, 0.0)), m.read(0b00, (1, 2, 1.0))   # p, then neither
((), ())
>>> [(text, origin) for text, origin in m.pending()]
[('F q', (0, 1, 0.0))]
>>> m.read(0b10, (2, 3, 2.0)), m.pending()                  # q comes
((), [])
"""

from __future__ import annotations

from ..diagnostics import UnsupportedError
from ..lang.printer import print_formula
from ..lang import formula as L
from .decode import BoundedCache

TRUE = ("t",)
FALSE = ("f",)


def _junction(tag: str, unit: tuple, zero: tuple, items) -> tuple:
    """``and`` (unit true, zero false) or ``or`` (unit false, zero true) of
    ``items``, flattened, without duplicates or units; the zero absorbs."""
    out = set()
    for x in items:
        if x == zero:
            return zero
        if x == unit:
            continue
        if x[0] == tag:
            out.update(x[1])
        else:
            out.add(x)
    if not out:
        return unit
    if len(out) == 1:
        return next(iter(out))
    return (tag, frozenset(out))


def _and(items) -> tuple:
    return _junction("and", TRUE, FALSE, items)


def _or(items) -> tuple:
    return _junction("or", FALSE, TRUE, items)


class _Atoms:
    def __init__(self):
        self.items: list[L.Formula] = []
        self.index: dict = {}

    def of(self, f: L.Formula) -> int:
        k = self.index.get(f)
        if k is None:
            k = self.index[f] = len(self.items)
            self.items.append(f)
        return k


def nnf(f: L.Formula, atoms: _Atoms, negated: bool = False) -> tuple:
    """``f`` (negated when ``negated``) in negation normal form as a tuple."""
    if isinstance(f, L.Not):
        return nnf(f.arg, atoms, not negated)
    if not L.is_temporal(f):
        if isinstance(f, L.BoolConst):
            return TRUE if f.value != negated else FALSE
        return ("a", atoms.of(f), not negated)
    if isinstance(f, L.And):
        parts = (nnf(f.left, atoms, negated), nnf(f.right, atoms, negated))
        return _or(parts) if negated else _and(parts)
    if isinstance(f, L.Or):
        parts = (nnf(f.left, atoms, negated), nnf(f.right, atoms, negated))
        return _and(parts) if negated else _or(parts)
    if isinstance(f, (L.Implies, L.Entails)):
        return nnf(L.Or(L.Not(f.left), f.right), atoms, negated)
    if isinstance(f, L.Iff):
        return nnf(L.Or(L.And(f.left, f.right), L.And(L.Not(f.left), L.Not(f.right))), atoms, negated)
    if isinstance(f, L.Next):
        return ("X", nnf(f.arg, atoms, negated))
    if isinstance(f, L.Always):
        return ("F" if negated else "G", nnf(f.arg, atoms, negated))
    if isinstance(f, L.Eventually):
        return ("G" if negated else "F", nnf(f.arg, atoms, negated))
    if isinstance(f, (L.Until, L.Unless)):
        if not negated:
            return ("U" if isinstance(f, L.Until) else "W", nnf(f.left, atoms), nnf(f.right, atoms))
        # ¬(φ U ψ) = ¬ψ W (¬φ ∧ ¬ψ);  ¬(φ W ψ) = ¬ψ U (¬φ ∧ ¬ψ)
        not_left, not_right = nnf(f.left, atoms, True), nnf(f.right, atoms, True)
        return ("W" if isinstance(f, L.Until) else "U", not_right, _and((not_left, not_right)))
    word = {L.Forall: "forall", L.Exists: "exists"}.get(type(f), type(f).__name__)
    raise UnsupportedError(f"{word} over a temporal formula in the monitor", f.span,
                           "a quantifier over a temporal formula is monitored only as a window assumption (forall x. G phi, phi reading one step and the next)")


def progress(f: tuple, val: int, cache: dict) -> tuple:
    """prog(f, σ) with σ the atoms whose bit is set in ``val``."""
    key = (f, val)
    r = cache.get(key)
    if r is not None:
        return r
    tag = f[0]
    if tag == "a":
        r = TRUE if ((val >> f[1]) & 1) == f[2] else FALSE
    elif tag in ("t", "f"):
        r = f
    elif tag == "and":
        r = _and(progress(x, val, cache) for x in f[1])
    elif tag == "or":
        r = _or(progress(x, val, cache) for x in f[1])
    elif tag == "X":
        r = f[1]
    elif tag == "G":
        r = _and((progress(f[1], val, cache), f))
    elif tag == "F":
        r = _or((progress(f[1], val, cache), f))
    else:  # U, W
        r = _or((progress(f[2], val, cache), _and((progress(f[1], val, cache), f))))
    if len(cache) >= 200_000:
        cache.clear()
    cache[key] = r
    return r


def _conjuncts(f: tuple) -> tuple:
    if f == TRUE:
        return ()
    if f[0] == "and":
        return tuple(sorted(f[1], key=repr))
    return (f,)


def has_eventuality(f: tuple) -> bool:
    tag = f[0]
    if tag in ("F", "U"):
        return True
    if tag in ("and", "or"):
        return any(has_eventuality(x) for x in f[1])
    if tag in ("X", "G"):
        return has_eventuality(f[1])
    if tag == "W":
        return has_eventuality(f[1]) or has_eventuality(f[2])
    return False


class Progression:
    """One formula monitored over a finite trace.  Origins are whatever the
    caller passes with each position, compared by their first item (the
    position); None is "from the start", earlier than any.  :meth:`read`
    returns the origins of the obligations that fail at that position.
    Residuals are numbered as they are first met, so a transition is one
    look-up of two small integers."""

    def __init__(self, formula: tuple, atoms: list[L.Formula]):
        self.atoms = atoms
        self._ids: dict = {}
        self._residuals: list = []
        self.rid = self._id((formula,))
        self.origins: list = [None]
        self._prog: dict = {}
        self._steps = BoundedCache(100_000)

    @property
    def residual(self) -> tuple:
        return self._residuals[self.rid]

    @staticmethod
    def of(f: L.Formula) -> "Progression":
        atoms = _Atoms()
        return Progression(nnf(f, atoms), atoms.items)

    def _id(self, residual: tuple) -> int:
        k = self._ids.get(residual)
        if k is None:
            k = self._ids[residual] = len(self._residuals)
            self._residuals.append(residual)
        return k

    def _transition(self, residual: tuple, val: int):
        """(new residual's number, each new conjunct's sources, the failed
        sources, whether the origins stay as they are); a source is an index
        into ``residual``, or -1 for "starts now"."""
        merged: dict = {}
        failed = []
        for k, c in enumerate(residual):
            if c[0] == "G":
                merged.setdefault(c, []).append(k)
                produced, source = progress(c[1], val, self._prog), -1
            else:
                produced, source = progress(c, val, self._prog), k
            if produced == FALSE:
                failed.append(k)
                continue
            for d in _conjuncts(produced):
                merged.setdefault(d, []).append(source)
        new = tuple(merged)
        sources = tuple(tuple(merged[d]) for d in new)
        # the same conjuncts, each from itself and perhaps from "now" (never
        # earlier than what it had): the origins do not change
        same = new == residual and all(k in src and all(x in (k, -1) for x in src) for k, src in enumerate(sources))
        if len(self._residuals) > 100_000:
            raise UnsupportedError("a temporal assumption whose residuals keep growing (more than 100,000) in the monitor", None)
        return self._id(new), sources, tuple(failed), same

    def read(self, val: int, origin) -> tuple:
        key = (self.rid, val)
        t = self._steps.get(key)
        if t is None:
            t = self._steps.put(key, self._transition(self._residuals[self.rid], val))
        new, sources, failed, same = t
        old = self.origins
        out = [old[k] if old[k] is not None else origin for k in failed] if failed else failed
        self.rid = new
        if same:
            return out
        origins = []
        for src in sources:
            best = origin
            for s in src:
                if s != -1:
                    o = old[s]
                    if o is None or o[0] < best[0]:
                        best = o
                        if o is None:
                            break
            origins.append(best)
        self.origins = origins
        return out

    def pending(self) -> list:
        """(text, origin) of every open eventuality at the end of the trace."""
        return [(self.show(c), o) for c, o in zip(self.residual, self.origins) if c[0] != "G" and has_eventuality(c)]

    def awaited(self) -> list:
        """For each open eventuality (as :meth:`pending`), what it waits for:
        the φ of each F φ and the ψ of each φ U ψ in it."""
        def targets(f):
            tag = f[0]
            if tag == "F":
                return [f[1]]
            if tag == "U":
                return [f[2]]
            if tag in ("and", "or"):
                return [t for x in sorted(f[1], key=repr) for t in targets(x)]
            if tag == "X":
                return targets(f[1])
            return []
        return [[self.show(t) for t in targets(c)] for c in self.residual if c[0] != "G" and has_eventuality(c)]

    def show(self, f: tuple) -> str:
        return print_formula(self.to_formula(f))

    def to_formula(self, f: tuple) -> L.Formula:
        tag = f[0]
        if tag == "t":
            return L.BoolConst(True)
        if tag == "f":
            return L.BoolConst(False)
        if tag == "a":
            atom = self.atoms[f[1]]
            return atom if f[2] else L.Not(atom)
        if tag in ("and", "or"):
            items = sorted((self.to_formula(x) for x in f[1]), key=print_formula)
            return L.conj(items) if tag == "and" else L.disj(items)
        if tag == "X":
            return L.Next(self.to_formula(f[1]))
        if tag == "G":
            return L.Always(self.to_formula(f[1]))
        if tag == "F":
            return L.Eventually(self.to_formula(f[1]))
        cls = L.Until if tag == "U" else L.Unless
        return cls(self.to_formula(f[1]), self.to_formula(f[2]))


def print_atom(f: L.Formula) -> str:
    return print_formula(f)
