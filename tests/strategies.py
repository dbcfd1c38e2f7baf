"""Hypothesis strategies for TeleoR programs, theories and formulas.

Import them from any test module (``tests/`` is on ``sys.path`` through
``tests/conftest.py``)::

    from strategies import formulas, programs, theories

    @given(formulas(props=("bot_in_front",), env_vars=("rot_spd",), resolved=True))
    def test_something(f): ...

Every strategy builds AST nodes (:mod:`tr_proofs.lang.ast`,
:mod:`tr_proofs.lang.formula`) in the shape the parser produces, so that
``parse(print(x)) == x`` is expected of each value; names avoid QuLog's
reserved words (``RESERVED``).  Each factory builds its strategy once per set
of arguments, so calling one inside ``@given`` costs nothing.

Names, numbers and terms
    ``atom_names()`` (plain and quoted), ``plain_names()``,
    ``var_names(temporal_letters=True, anonymous=True)``, ``numbers(negative=True)``,
    ``expressions(variables=None, ops=<levels>, max_depth=3)`` (operator trees:
    precedence and associativity), ``terms(variables=None, atoms=None,
    max_leaves=6)``, ``calls(...)``.
Types and conditions
    ``type_exprs()``, ``ann_types()``, ``conditions(variables=None, atoms=None,
    depth=2)`` (``&``, ``not``, ``once``, ``exists``, ``forall``, comparisons,
    arithmetic, lists with ``,..``), ``guards(...)`` (conditions that may
    follow another rule).
Actions and items
    ``tel_actions()`` (``()``, calls, tuples, timed sequences), ``qactions()``,
    ``tel_rules()`` (``commit_while``/``or_while``/``min_time``, ``++``, ``~+>``),
    ``procedures()`` (with ``>>> <<<`` blocks), ``type_defs()`` (enumerations,
    open ``| ...`` ones, constructors, ranges, macro types), ``declarations()``
    (both keyword generations), ``rel_rules()``, ``fun_rules()``,
    ``act_rules()``, ``program_items()``, ``programs(min_items=1, max_items=6)``
    (a tuple of items, as ``parse_program(text).items``).
Formulas and theories
    ``formulas(props=("p", "q"), env_vars=("x", "y"), values=("left", "right"),
    variables=("S", "K"), temporal=True, quantifiers=True, primed=False,
    entails=False, beliefs=True, comparisons=True, resolved=False,
    max_depth=4)``: formulas over the given boolean env variables (``props``),
    numeric or enumerated env variables (``env_vars``), atoms to compare with
    (``values``) and quantified variables (``variables``, never G F X U W).
    ``resolved=True`` writes env reads as :class:`~tr_proofs.lang.formula.EnvRef`
    (the shape after ``logic.resolve``); ``resolved=False`` as the parser reads
    them (unprimed ``x`` is an ``Atom``, ``x'`` an ``EnvRef``).
    ``assumptions(kind)`` (the shape each of sensor, action, physics, system
    allows), ``theory_items()``, ``theories(min_items=1, max_items=6)``.

A limit of the grammar rather than of these strategies: TeleoR rules and case
alternatives have no separator, so a guard that prints starting with ``(`` or
``-`` would be read as continuing the previous rule's action; ``guards`` gives
such a guard a leading ``true &`` (see :func:`_leads_safely`).
"""

from __future__ import annotations

import functools
from typing import Optional, Sequence

from hypothesis import strategies as st

from tr_proofs.lang import ast as A
from tr_proofs.lang.printer import print_condition
from tr_proofs.lang import formula as L

def _memo(factory):
    """Build each strategy once per set of arguments, so that hypothesis reuses
    it (building nested strategies on every call is slow), behind a
    ``deferred`` so that its repr stays one line instead of the whole tree."""
    cache: dict = {}

    @functools.wraps(factory)
    def wrapper(*args, **kwargs):
        key = (args, tuple(sorted(kwargs.items())))
        try:
            return cache[key]
        except KeyError:
            made = factory(*args, **kwargs)
            cache[key] = wrapped = st.deferred(lambda: made)
            return wrapped
        except TypeError:  # unhashable arguments: build afresh
            return factory(*args, **kwargs)

    return wrapper


# Words the grammar (or the QuLog manual) reserves; never generated as names.
RESERVED = frozenset(
    """
    act active actuated always assume atomic_action bel case commit_while def default
    diff discrete do durative dyn env eventually except exists false forall from
    from_thread fun import in init int inter mfun min_time mod mrel next not num of
    once or or_while query_at receive rel rem repeat retry task tel tel_action
    tel_atomic tel_percept tel_start teleor percept timeout to to_thread true try
    union unless until wait wait_case while
    """.split()
)
TEMPORAL_LETTERS = ("G", "F", "X", "U", "W")

_POOL_ATOMS = ("a", "b", "bottle", "drop", "left", "right", "centre", "near", "far", "robot", "see", "move", "turn")
_POOL_VARS = ("X", "Y", "Th", "Dist", "Dir", "Fs", "Ts", "N", "L", "_", "_Rest")


@_memo
def atom_names() -> st.SearchStrategy[str]:
    """Plain atoms, mostly from a small pool (so that names repeat), sometimes
    quoted ones such as ``'it''s'``."""
    plain = st.from_regex(r"[a-z][a-z0-9_]{0,6}", fullmatch=True).filter(lambda s: s not in RESERVED)
    quoted = st.text(alphabet="ab Z'\\\n%.", min_size=1, max_size=5).filter(lambda s: not s.isidentifier())
    return st.one_of(st.sampled_from(_POOL_ATOMS), plain, quoted).filter(lambda s: s not in RESERVED)


@_memo
def plain_names() -> st.SearchStrategy[str]:
    """Lower-case identifiers (for functors of declarations, env variables ...)."""
    return st.one_of(
        st.sampled_from(_POOL_ATOMS),
        st.from_regex(r"[a-z][a-z0-9_]{0,6}", fullmatch=True),
    ).filter(lambda s: s not in RESERVED)


@_memo
def var_names(temporal_letters: bool = True, anonymous: bool = True) -> st.SearchStrategy[str]:
    """Variable names; ``G F X U W`` are ordinary variables in programs and
    inside ``bel``/``do``, so they are included unless ``temporal_letters`` is
    False (formula variables)."""
    pool = _POOL_VARS if anonymous else tuple(v for v in _POOL_VARS if v != "_")
    regex = st.from_regex(r"[A-Z][A-Za-z0-9_]{0,4}", fullmatch=True)
    out = st.one_of(st.sampled_from(pool), regex, st.sampled_from(TEMPORAL_LETTERS))
    if not temporal_letters:
        out = out.filter(lambda v: v not in TEMPORAL_LETTERS)
    if not anonymous:
        out = out.filter(lambda v: v != "_")
    return out


@_memo
def numbers(negative: bool = True) -> st.SearchStrategy[A.Num]:
    """Integers and decimals as the parser reads them (``3``, ``0.5``, ``-2``)."""
    low = -50 if negative else 0
    ints = st.integers(low, 200).map(A.Num.of)
    decimals = st.builds(
        lambda whole, frac: A.Num.of(f"{whole}.{frac}"),
        st.integers(low, 20),
        st.sampled_from(["0", "5", "25", "75", "125"]),
    )
    return st.one_of(ints, decimals)


@_memo
def _strings() -> st.SearchStrategy[A.Str]:
    return st.text(alphabet='ab "\\\n\t%\'', max_size=6).map(A.Str)


# The term operators by precedence level, loosest first (the manual's Section 8).
_TERM_OP_LEVELS = (
    ("<>", "++"),
    ("+", "-", "union", "diff", "/\\", "\\/"),
    ("*", "/", "//", "mod", "rem", ">>", "<<", "inter"),
    ("**",),
)
_TERM_OPS = tuple(op for level in _TERM_OP_LEVELS for op in level)


@st.composite
def _op_trees(draw, leaf, ops, depth: int):
    """An operator tree drawn top-down: ``BinOp`` over ``ops``, prefix ``-`` and
    ``leaf``; a depth budget keeps nested operators (the cases precedence and
    associativity decide) common."""
    if depth <= 0 or draw(st.integers(0, 3)) == 0:
        return draw(leaf)
    if draw(st.integers(0, 5)) == 0:
        arg = draw(_op_trees(leaf, ops, depth - 1))
        return A.UnOp("-", arg) if not isinstance(arg, A.Num) else arg
    # pick a precedence level first, so that the rarer levels meet each other
    op = draw(st.sampled_from(draw(st.sampled_from(ops))))
    left = draw(_op_trees(leaf, ops, depth - 1))
    return A.BinOp(op, left, draw(_op_trees(leaf, ops, depth - 1)))


@_memo
def expressions(
    variables: Optional[st.SearchStrategy[str]] = None,
    ops: Sequence[Sequence[str]] = _TERM_OP_LEVELS,
    max_depth: int = 3,
) -> st.SearchStrategy[A.Term]:
    """Arithmetic and operator expressions over variables, atoms and numbers
    (``X + 1``, ``-(A ** 2)``, ``L <> [b]``); ``ops`` lists the operators, a
    tuple per precedence level."""
    variables = variables if variables is not None else var_names()
    leaf = st.one_of(
        variables.map(A.Var),
        st.sampled_from(_POOL_ATOMS).map(A.Atom),
        numbers(),
        st.builds(lambda n: A.UnOp("#", A.Var(n)), variables),
    )
    return _op_trees(leaf, tuple(tuple(level) for level in ops), max_depth)


def _negate(t: A.Term) -> A.Term:
    """Prefix minus; on a number the parser folds it into the literal, so a
    number is left alone."""
    return t if isinstance(t, A.Num) else A.UnOp("-", t)


@_memo
def terms(
    variables: Optional[st.SearchStrategy[str]] = None,
    atoms: Optional[st.SearchStrategy[str]] = None,
    max_leaves: int = 6,
) -> st.SearchStrategy[A.Term]:
    """QuLog terms: variables, atoms, numbers, strings, compounds, curried and
    variable-functor calls, lists (closed, ``[H,..T]``, ``[H,..]``), tuples,
    arithmetic and the other infix operators, ``-``, ``#``, ``$global``,
    ``name@host`` handles and list comprehensions."""
    variables = variables if variables is not None else var_names()
    atoms = atoms if atoms is not None else atom_names()
    leaves = st.one_of(
        variables.map(A.Var),
        atoms.map(A.Atom),
        numbers(),
        _strings(),
        plain_names().map(lambda n: A.UnOp("$", A.Atom(n))),
        expressions(variables),
    )

    def extend(inner: st.SearchStrategy[A.Term]) -> st.SearchStrategy[A.Term]:
        args = st.lists(inner, max_size=3).map(tuple)
        return st.one_of(
            st.builds(A.Compound, atoms, args),
            st.builds(A.Apply, variables.filter(lambda v: v != "_").map(A.Var), args),
            st.builds(A.Apply, st.builds(A.Compound, atoms, args), args),
            st.builds(A.ListTerm, st.lists(inner, max_size=3).map(tuple)),
            st.builds(A.ListTerm, st.lists(inner, min_size=1, max_size=3).map(tuple), variables.map(A.Var)),
            st.builds(A.ListTerm, st.lists(inner, min_size=1, max_size=2).map(tuple),
                      st.lists(inner, max_size=2).map(lambda xs: A.ListTerm(tuple(xs)))),
            st.one_of(st.just(()), st.lists(inner, min_size=2, max_size=3).map(tuple)).map(A.TupleTerm),
            st.builds(A.BinOp, st.sampled_from(_TERM_OPS), inner, inner),
            inner.map(_negate),
            inner.map(lambda t: A.UnOp("#", t)),
            st.builds(A.AgentHandle, st.one_of(atoms.map(A.Atom), variables.map(A.Var)), st.none(),
                      st.one_of(atoms.map(A.Atom), variables.map(A.Var))),
            st.builds(lambda e, c: A.Comprehension("list", e, c), inner,
                      st.builds(A.Query, st.builds(A.Compound, atoms, args))),
        )

    return st.recursive(leaves, extend, max_leaves=max_leaves)


@_memo
def calls(
    variables: Optional[st.SearchStrategy[str]] = None,
    atoms: Optional[st.SearchStrategy[str]] = None,
    args: Optional[st.SearchStrategy[A.Term]] = None,
) -> st.SearchStrategy[A.Term]:
    """A call term: ``f(...)``, an atom, or ``Var(...)``."""
    atoms = atoms if atoms is not None else atom_names()
    variables = variables if variables is not None else var_names()
    args = args if args is not None else terms(variables, atoms, max_leaves=3)
    arg_tuples = st.lists(args, max_size=3).map(tuple)
    return st.one_of(
        st.builds(A.Compound, atoms, arg_tuples),
        atoms.map(A.Atom),
        st.builds(A.Apply, variables.filter(lambda v: v != "_").map(A.Var), arg_tuples),
    )


# ------------------------------------------------------------------------ types

_CODE_KINDS = ("rel", "act", "dyn", "tel")
_TYPE_NAMES = ("num", "int", "atom", "string", "term", "bool", "thing", "dir", "list", "set", "nat")


@_memo
def _type_names() -> st.SearchStrategy[str]:
    return st.one_of(st.sampled_from(_TYPE_NAMES), plain_names())


@_memo
def type_exprs(max_leaves: int = 4) -> st.SearchStrategy[A.TypeExpr]:
    """Type expressions: names, applications ``list(?int)``, type variables,
    tuples and code types ``rel(...)``, ``fun(...) -> T``."""
    leaves = st.one_of(
        _type_names().map(A.TypeName),
        var_names(anonymous=False).filter(lambda v: not v.startswith("_")).map(A.TypeVar),
    )

    def extend(inner):
        moded = st.one_of(inner, st.builds(A.ModedType, st.sampled_from(("!", "?", "??")), st.one_of(st.none(), inner)))
        type_list = st.lists(moded, min_size=1, max_size=3).map(tuple)
        return st.one_of(
            st.builds(A.TypeName, _type_names(), type_list),
            st.lists(inner, min_size=2, max_size=3).map(lambda ts: A.TupleType(tuple(ts))),
            st.builds(A.CodeType, st.sampled_from(_CODE_KINDS), st.one_of(st.just(()), type_list)),
            st.builds(lambda args, res: A.CodeType("fun", args, res), st.one_of(st.just(()), type_list), inner),
        )

    return st.recursive(leaves, extend, max_leaves=max_leaves)


@_memo
def ann_types() -> st.SearchStrategy[A.TypeExpr]:
    """A declared argument's type: a type, a moded type ``?int``, or a bare mode."""
    return st.one_of(
        type_exprs(),
        st.builds(A.ModedType, st.sampled_from(("!", "?", "??")), st.one_of(st.none(), type_exprs())),
    )


# ------------------------------------------------------------------- conditions

_TEST_OPS = ("=", "==", "\\=", "=@", "<", ">", "=<", ">=", "@<", "@>", "@=<", "@>=", "in")


@_memo
def conditions(
    variables: Optional[st.SearchStrategy[str]] = None,
    atoms: Optional[st.SearchStrategy[str]] = None,
    depth: int = 2,
) -> st.SearchStrategy[A.Condition]:
    """QuLog conditions as they stand in guards and rule bodies."""
    variables = variables if variables is not None else var_names()
    atoms = atoms if atoms is not None else atom_names()
    term = terms(variables, atoms, max_leaves=4)
    simple = st.one_of(
        calls(variables, atoms, term).map(A.Query),
        st.builds(A.Comparison, st.sampled_from(_TEST_OPS), term, term),
        st.booleans().map(A.Truth),
    )
    if depth <= 0:
        return simple
    inner = conditions(variables, atoms, depth - 1)
    bound = st.lists(var_names(anonymous=False), min_size=1, max_size=2).map(tuple)
    return st.one_of(
        simple,
        simple,
        st.lists(inner, min_size=2, max_size=3).map(lambda cs: A.Conj(tuple(cs))),
        inner.map(A.Negation),
        inner.map(A.Once),
        st.builds(A.ExistsCond, bound, inner),
        st.builds(A.ForallCond, bound, inner, inner),
    )


def _leads_safely(c: A.Condition) -> A.Condition:
    """A guard that follows another rule's action must not print starting with
    ``(`` or ``-`` (the grammar would read it as continuing that action), so
    such a guard gets a leading ``true &``."""
    if print_condition(c).startswith(("(", "-")):
        return A.Conj((A.Truth(True), c))
    return c


@_memo
def guards(variables=None, atoms=None, depth: int = 2) -> st.SearchStrategy[A.Condition]:
    """Conditions that can follow a rule's action (see :func:`_leads_safely`)."""
    return conditions(variables, atoms, depth).map(_leads_safely)


# --------------------------------------------------------------------- actions


@_memo
def _tr_items(variables=None, atoms=None) -> st.SearchStrategy[A.Term]:
    variables = variables if variables is not None else var_names()
    atoms = atoms if atoms is not None else atom_names()
    args = st.lists(terms(variables, atoms, max_leaves=3), max_size=3).map(tuple)
    return st.one_of(
        st.builds(A.Compound, atoms, args),
        atoms.map(A.Atom),
        variables.map(A.Var),
        st.builds(A.Apply, variables.filter(lambda v: v != "_").map(A.Var), args),
    )


@_memo
def tel_actions(variables=None, atoms=None) -> st.SearchStrategy[A.TelAction]:
    """``()``, a call, a tuple of primitive actions, or a timed sequence."""
    item = _tr_items(variables, atoms)
    duration = st.one_of(numbers(negative=False), var_names().map(A.Var))
    timed = st.lists(st.tuples(item, st.one_of(st.none(), duration)), min_size=1, max_size=3).map(tuple)
    return st.one_of(
        st.just(A.TelAction(())),
        st.lists(item, min_size=1, max_size=3).map(lambda xs: A.TelAction(tuple(xs))),
        st.lists(item, min_size=2, max_size=3).map(lambda xs: A.TelAction(tuple(xs), parenthesized=True)),
        timed.map(lambda ts: A.TelAction((), ts)),
    )


@_memo
def _send_targets(variables, atoms):
    part = st.one_of(atoms.map(A.Atom), variables.map(A.Var))
    return st.one_of(
        part,
        st.builds(A.AgentHandle, part, st.none(), part),
        st.builds(A.AgentHandle, part, part, st.none()),
        st.builds(A.AgentHandle, part, part, part),
    )


@_memo
def _pp_actions(variables, atoms) -> st.SearchStrategy[A.QAction]:
    """The one-shot actions after ``++`` or ``~+>``: calls, sends, assignments."""
    term = terms(variables, atoms, max_leaves=3)
    return st.one_of(
        calls(variables, atoms, term).map(A.QCall),
        st.builds(A.QSend, st.builds(A.Compound, atoms, st.lists(term, max_size=2).map(tuple)),
                  st.sampled_from(("to", "to_thread")), _send_targets(variables, atoms)),
        st.builds(A.QAssign, plain_names(), st.sampled_from((":=", "+:=", "-:=")), term),
    )


@_memo
def _action_seqs(variables, atoms, depth: int) -> st.SearchStrategy[A.ActionSeq]:
    return st.lists(qactions(variables, atoms, depth), min_size=1, max_size=3).map(lambda xs: A.ActionSeq(tuple(xs)))


@_memo
def qactions(variables=None, atoms=None, depth: int = 1) -> st.SearchStrategy[A.QAction]:
    """QuLog actions of act rules: calls, sends, assignments, blocks, forall,
    case and ``?(query)``."""
    variables = variables if variables is not None else var_names()
    atoms = atoms if atoms is not None else atom_names()
    pp = _pp_actions(variables, atoms)
    if depth <= 0:
        return pp
    seq = _action_seqs(variables, atoms, depth - 1)
    cond = conditions(variables, atoms, 1)
    bound = st.lists(var_names(anonymous=False), min_size=1, max_size=2).map(tuple)
    alternatives = st.lists(st.tuples(guards(variables, atoms, 1), seq), min_size=1, max_size=3).map(tuple)
    return st.one_of(
        pp,
        pp,
        st.just(A.QBlock(None)),
        seq.map(A.QBlock),
        st.builds(A.QForall, bound, cond, seq),
        alternatives.map(lambda alts: A.QCase("case", alts)),
        cond.map(A.QQuery),
    )


@_memo
def tel_rules(variables=None, atoms=None) -> st.SearchStrategy[A.TelRule]:
    """TeleoR rules with ``commit_while``/``or_while``/``min_time``, ``++`` and ``~+>``."""
    variables = variables if variables is not None else var_names()
    atoms = atoms if atoms is not None else atom_names()
    guard = guards(variables, atoms)
    pp = st.one_of(
        st.lists(_pp_actions(variables, atoms), min_size=1, max_size=2).map(tuple),
        _action_seqs(variables, atoms, 0).map(lambda seq: (A.QBlock(seq),)),
    )
    min_time = st.one_of(st.none(), numbers(negative=False))
    while_part = st.one_of(
        st.just((None, None, None)),
        st.tuples(st.sampled_from(("commit_while", "or_while", "while")), guards(variables, atoms, 1), min_time),
        st.tuples(st.sampled_from(("commit_while", "or_while")), st.none(), numbers(negative=False)),
    )

    def build(g, w, action, extra, pp_only):
        kind, cond, t = w
        if pp_only:
            return A.TelRule(g, None, kind, cond, t, extra or (A.QCall(A.Atom("beep")),), True)
        return A.TelRule(g, action, kind, cond, t, extra if extra else None, False)

    return st.builds(build, guard, while_part, tel_actions(variables, atoms), st.one_of(st.none(), pp),
                     st.booleans())


@_memo
def procedures(variables=None, atoms=None) -> st.SearchStrategy[A.Procedure]:
    variables = variables if variables is not None else var_names()
    atoms = atoms if atoms is not None else atom_names()

    @st.composite
    def build(draw):
        name = draw(plain_names())
        params = tuple(draw(st.lists(st.one_of(var_names().map(A.Var), numbers(), atom_names().map(A.Atom)), max_size=3)))
        rules = tuple(draw(st.lists(tel_rules(variables, atoms), min_size=1, max_size=4)))
        reactive = None
        if draw(st.booleans()):
            i = draw(st.integers(0, len(rules)))
            j = draw(st.integers(i, len(rules)))
            reactive = (i, j)
        return A.Procedure(name, params, rules, reactive)

    return build()


# ------------------------------------------------------------------------ items


@_memo
def _type_term_args() -> st.SearchStrategy[A.Term]:
    """Argument types of enumeration constructors, in the term form the parser
    keeps them in."""
    name = _type_names().map(A.Atom)
    return st.one_of(
        name,
        st.builds(lambda n, a: A.Compound(n, (a,)), _type_names(), name),
        var_names(anonymous=False).filter(lambda v: not v.startswith("_")).map(A.Var),
        st.builds(lambda m, a: A.Compound(m, (a,)), st.sampled_from(("!", "?", "??")), name),
        st.lists(name, min_size=2, max_size=3).map(lambda xs: A.TupleTerm(tuple(xs))),
    )


@_memo
def _enum_values() -> st.SearchStrategy[A.Term]:
    return st.one_of(
        atom_names().map(A.Atom),
        st.builds(A.Compound, plain_names(), st.lists(_type_term_args(), max_size=3).map(tuple)),
        _strings(),
        numbers(),
    )


@_memo
def type_defs() -> st.SearchStrategy[A.TypeDef]:
    """``def t ::= a | b``, open ``def t ::= a | b | ...``, constructor types,
    ranges ``0 .. 9`` and ``(1 .. 16)``, and macro types ``def t == a || b``."""
    params = st.lists(var_names(anonymous=False).filter(lambda v: not v.startswith("_")), max_size=2).map(tuple)
    enum = st.builds(
        A.EnumType,
        st.lists(_enum_values(), min_size=1, max_size=4).map(tuple),
        st.booleans(),
        parenthesized=st.booleans(),
    )
    ranges = st.builds(lambda lo, width, paren: A.RangeType(lo, lo + width, parenthesized=paren),
                       st.integers(0, 20), st.integers(0, 20), st.booleans())
    macro = st.lists(type_exprs(), min_size=1, max_size=3).map(lambda ts: A.MacroType(tuple(ts)))
    doc = st.one_of(st.none(), st.text(alphabet="ab .'", max_size=8))
    return st.builds(A.TypeDef, plain_names(), params, st.one_of(enum, ranges, macro), doc)


_DECL_KINDS = ("percept", "durative", "discrete", "tel_percept", "tel_action", "teleor action",
               "tel", "tel_start", "tel_atomic", "rel", "mrel", "dyn", "act")


@_memo
def declarations() -> st.SearchStrategy[A.Declaration]:
    """Declarations of both keyword generations (``percept``/``durative``/
    ``discrete`` and ``tel_percept``/``tel_action``), relations, functions ...,
    with named, moded and defaulted arguments and doc strings."""
    param = st.builds(
        A.Param,
        ann_types(),
        st.one_of(st.none(), var_names(anonymous=False)),
        st.one_of(st.none(), terms(max_leaves=2)),
    )
    sig = st.builds(A.Signature, plain_names(), st.lists(param, max_size=3).map(tuple))
    fun_sig = st.builds(A.Signature, plain_names(), st.lists(param, max_size=3).map(tuple), type_exprs())
    doc = st.one_of(st.none(), st.text(alphabet="ab .'", max_size=8))
    return st.one_of(
        st.builds(A.Declaration, st.sampled_from(_DECL_KINDS), st.lists(sig, min_size=1, max_size=3).map(tuple), doc),
        st.builds(A.Declaration, st.sampled_from(("fun", "mfun")), st.lists(fun_sig, min_size=1, max_size=2).map(tuple), doc),
    )


@_memo
def _heads(variables=None, atoms=None) -> st.SearchStrategy[A.Term]:
    args = st.lists(terms(variables, atoms, max_leaves=3), max_size=3).map(tuple)
    compound = st.builds(A.Compound, plain_names(), args)
    return st.one_of(compound, compound, plain_names().map(A.Atom), st.builds(A.Apply, compound, args))


@_memo
def rel_rules() -> st.SearchStrategy[A.RelRule]:
    """Facts, ``head :: guard``, ``head <= body`` and ``head :: guard <= body``."""
    return st.builds(A.RelRule, _heads(), st.one_of(st.none(), conditions()), st.one_of(st.none(), conditions()))


@_memo
def fun_rules() -> st.SearchStrategy[A.FunRule]:
    return st.builds(A.FunRule, _heads(), st.one_of(st.none(), conditions()), terms())


@_memo
def act_rules() -> st.SearchStrategy[A.ActRule]:
    return st.builds(A.ActRule, _heads(), st.one_of(st.none(), conditions()), _action_seqs(var_names(), atom_names(), 1))


@_memo
def _global_nums() -> st.SearchStrategy[A.GlobalNum]:
    return st.one_of(
        st.builds(A.GlobalNum, st.just("int"), plain_names(), st.integers(-9, 99).map(A.Num.of)),
        st.builds(A.GlobalNum, st.just("num"), plain_names(), numbers()),
    )


@_memo
def program_items() -> st.SearchStrategy[A.Item]:
    return st.one_of(
        type_defs(),
        declarations(),
        rel_rules(),
        fun_rules(),
        act_rules(),
        procedures(),
        _global_nums(),
        calls().map(A.Directive),
    )


@_memo
def programs(min_items: int = 1, max_items: int = 6) -> st.SearchStrategy[tuple[A.Item, ...]]:
    """A whole program: a tuple of items, as ``parse_program(...).items``."""
    return st.lists(program_items(), min_size=min_items, max_size=max_items).map(tuple)


# --------------------------------------------------------------------- formulas

_CMP_OPS = ("=", "\\=", "<", ">", "=<", ">=")


@_memo
def formulas(
    props: Sequence[str] = ("p", "q"),
    env_vars: Sequence[str] = ("x", "y"),
    values: Sequence[str] = ("left", "right"),
    variables: Sequence[str] = ("S", "K"),
    *,
    temporal: bool = True,
    quantifiers: bool = True,
    primed: bool = False,
    entails: bool = False,
    beliefs: bool = True,
    comparisons: bool = True,
    resolved: bool = False,
    max_depth: int = 4,
) -> st.SearchStrategy[L.Formula]:
    """Formulas of the paper's logic over the given names.

    ``props`` are boolean env variables (standing alone), ``env_vars`` numeric
    or enumerated ones (compared), ``values`` atoms to compare with,
    ``variables`` the names quantifiers bind (never G F X U W).  ``temporal``
    adds G F X U W, ``quantifiers`` forall/exists (typed or not), ``primed``
    primed env reads, ``entails`` ``|-`` anywhere, ``beliefs`` bel/do/active.
    """
    if any(v in TEMPORAL_LETTERS for v in variables):
        raise ValueError("G, F, X, U and W are operators in formulas, not variables")
    atoms = _formula_atoms(props, env_vars, values, variables, primed=primed, beliefs=beliefs,
                           comparisons=comparisons, resolved=resolved)
    quant_vars = st.lists(
        st.builds(L.QVar, st.sampled_from(tuple(variables)), st.one_of(st.none(), type_exprs(max_leaves=2))),
        min_size=1, max_size=2,
    ).map(tuple) if variables else None

    unary: list = [L.Not]
    binary: list = [L.And, L.Or, L.Implies, L.Iff]
    if temporal:
        unary += [L.Always, L.Eventually, L.Next]
        binary += [L.Until, L.Unless]
    if entails:
        binary.append(L.Entails)
    if quantifiers and quant_vars is not None:
        unary += [L.Forall, L.Exists]
    return _trees(atoms, tuple(unary), tuple(binary), quant_vars, max_depth)


@st.composite
def _trees(draw, atoms, unary, binary, quant_vars, depth):
    """A formula tree drawn top-down with an explicit depth budget (hypothesis's
    ``recursive`` leans heavily towards unary chains here)."""
    if depth <= 0 or draw(st.integers(0, 3)) == 0:
        return draw(atoms)
    kind = draw(st.sampled_from(unary + binary))
    if kind in (L.Forall, L.Exists):
        return kind(draw(quant_vars), draw(_trees(atoms, unary, binary, quant_vars, depth - 1)))
    if kind in unary:
        return kind(draw(_trees(atoms, unary, binary, quant_vars, depth - 1)))
    left = draw(_trees(atoms, unary, binary, quant_vars, depth - 1))
    return kind(left, draw(_trees(atoms, unary, binary, quant_vars, depth - 1)))


@_memo
def _formula_atoms(props, env_vars, values, variables, *, primed, beliefs, comparisons, resolved):
    def env_read(name: str, prime: bool) -> A.Term:
        if prime or resolved:
            return L.EnvRef(name, prime)
        return A.Atom(name)

    primes = st.booleans() if primed else st.just(False)
    leaves = [numbers()]
    if env_vars:
        leaves.append(st.builds(env_read, st.sampled_from(tuple(env_vars)), primes))
    if variables:
        leaves.append(st.sampled_from(tuple(variables)).map(A.Var))
    if values:
        leaves.append(st.sampled_from(tuple(values)).map(A.Atom))
    leaf = st.one_of(leaves)
    expr = _op_trees(leaf, (("+", "-"), ("*", "/")), 3)
    out = [st.booleans().map(L.BoolConst)]
    if comparisons:
        out.append(st.builds(L.Compare, st.sampled_from(_CMP_OPS), expr, expr))
    if props:
        prop = st.builds(L.Prop, st.sampled_from(tuple(props)), primes)
        out += [prop, prop]
    if beliefs:
        qvars = st.sampled_from(tuple(variables) + ("_", "G", "Th")) if variables else var_names()
        arg = st.one_of(qvars.map(A.Var), st.sampled_from(_POOL_ATOMS).map(A.Atom), numbers())
        call = st.builds(A.Compound, st.sampled_from(_POOL_ATOMS), st.lists(arg, max_size=3).map(tuple))
        query = st.one_of(call.map(A.Query), st.sampled_from(_POOL_ATOMS).map(lambda n: A.Query(A.Atom(n))),
                          st.builds(lambda a, b: A.Conj((a, A.Negation(b))), call.map(A.Query), call.map(A.Query)),
                          st.builds(A.ExistsCond, st.just(("D",)), call.map(A.Query)))
        out.append(st.one_of(
            query.map(L.Bel),
            st.one_of(call, st.sampled_from(_POOL_ATOMS).map(A.Atom), st.just(A.TupleTerm(()))).map(L.Do),
            st.builds(L.Active, call, st.integers(1, 9)),
        ))
    return st.one_of(out)


# ------------------------------------------------------------------- theories

_ENV = ("x", "y", "rot_spd", "fwd_spd")
_PROPS = ("bot_in_front", "p")


@_memo
def assumptions(kind: str, resolved: bool = False) -> st.SearchStrategy[L.Formula]:
    """A formula of the shape each assumption kind allows (DESIGN.md):
    sensor ``env |- beliefs``, action ``[forall S.] do/bel |- env``, physics an
    LTL formula over env only, system an LTL formula over the whole state."""
    env = formulas(_PROPS, _ENV, (), ("S", "K"), temporal=False, quantifiers=False, beliefs=False, resolved=resolved, max_depth=2)
    control = formulas((), (), (), ("S",), temporal=False, comparisons=False, resolved=resolved, max_depth=1)
    belief = st.builds(L.Bel, st.builds(A.Query, calls(st.sampled_from(("D", "R", "_")), st.just("see"))))
    if kind == "sensor":
        return st.builds(L.Entails, env, st.one_of(belief, belief.map(L.Not)))
    if kind == "action":
        body = st.builds(L.Entails, control, env)
        return st.one_of(body, st.builds(L.Forall, st.just((L.QVar("S"),)), body))
    if kind == "physics":
        return formulas(_PROPS, _ENV, (), ("K",), temporal=True, beliefs=False, resolved=resolved, max_depth=3)
    if kind == "system":
        return formulas(_PROPS, _ENV, (), ("K", "L"), temporal=True, primed=True, resolved=resolved, max_depth=3)
    raise ValueError(f"unknown assumption kind {kind!r}")


@_memo
def _labels() -> st.SearchStrategy[str]:
    return st.one_of(st.integers(1, 20).map(str), plain_names(), st.sampled_from(("frame", "Action", "Ax1")))


@_memo
def theory_items() -> st.SearchStrategy[A.Item]:
    """``import``, ``env``, ``actuated``, ``init``, ``assume (label) kind:`` and ``task``."""
    env_var = st.builds(A.EnvVar, st.sampled_from(_ENV + _PROPS), st.one_of(
        st.sampled_from(("num", "int", "bool", "dir")).map(A.TypeName), type_exprs(max_leaves=2)))
    kinds = st.sampled_from(A.ASSUMPTION_KINDS)
    return st.one_of(
        st.text(alphabet="ab/._ \\\"", min_size=1, max_size=10).map(A.Import),
        st.lists(env_var, min_size=1, max_size=3).map(lambda vs: A.EnvDecl(tuple(vs))),
        st.lists(st.sampled_from(_ENV), min_size=1, max_size=3).map(lambda ns: A.Actuated(tuple(ns))),
        formulas(_PROPS, _ENV, ("bottle",), ("K",), temporal=False, max_depth=2).map(A.Init),
        kinds.flatmap(lambda k: st.builds(A.Assume, _labels(), st.just(k), assumptions(k))),
        st.builds(A.Compound, plain_names(), st.lists(atom_names().map(A.Atom), max_size=2).map(tuple)).map(A.Task),
    )


@_memo
def theories(min_items: int = 1, max_items: int = 6) -> st.SearchStrategy[tuple[A.Item, ...]]:
    """A theory file's items: program items mixed with theory items."""
    return st.lists(st.one_of(theory_items(), theory_items(), program_items()), min_size=min_items, max_size=max_items).map(tuple)


__all__ = [
    "RESERVED", "TEMPORAL_LETTERS", "atom_names", "plain_names", "var_names", "numbers", "expressions", "terms", "calls",
    "type_exprs", "ann_types", "conditions", "guards", "tel_actions", "qactions", "tel_rules", "procedures",
    "type_defs", "declarations", "rel_rules", "fun_rules", "act_rules", "program_items", "programs",
    "formulas", "assumptions", "theory_items", "theories",
]
