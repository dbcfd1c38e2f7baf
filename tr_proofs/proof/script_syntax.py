"""The proof-script language's parse: lark's tree of a ``.trp`` file turned
into :mod:`.script`'s classes.

Kept apart from :mod:`.script` so that reading a script whose tree is already
known (:mod:`tr_proofs.syntax.astcache`) imports neither lark nor the parser;
:func:`.script.parse_script_text` imports this module when it parses (its
classes are :mod:`.script_tree`'s, which this module alone may not import back).
"""

from __future__ import annotations

from typing import Optional

from lark import v_args

from ..diagnostics import Source, Span
from ..lang import formula as L
from ..syntax import parser as P
from .script_tree import (MAX_POSITION_DIGITS, Definition, FactSpec, Justification, PosSpec, RankedItem, ScriptImport, Step,
                          TheoremSpec)


def _kw_end(source: Source, meta) -> Optional[Span]:
    """The span of a block's closing ``qed``."""
    if meta is None or getattr(meta, "empty", True):
        return None
    return Span(source, meta.end_line, max(1, meta.end_column - 3), meta.end_line, meta.end_column)


@v_args(meta=True, inline=True)
class ScriptToAst(P.ToAst):
    extra_grammar = "proof.lark"

    def proof_script(self, meta, path, *rest):
        task = None
        items = []
        imports = []
        for r in rest:
            if isinstance(r, _Task):
                task = r.term
            elif isinstance(r, ScriptImport):
                imports.append(r)
            else:
                items.append(r)
        text = str(path)[1:-1]
        return (text, Span(self.source, path.line, path.column, path.end_line or path.line, path.end_column or path.column), task,
                tuple(items), tuple(imports))

    def p_import(self, meta, path):
        return ScriptImport(str(path)[1:-1], self._s(meta))

    def p_task(self, meta, term):
        return _Task(term)

    def p_define(self, meta, name, formula):
        self._declares(name, "a definition")
        return Definition(P.atom_name(name), formula, self._s(meta))

    def p_kind(self, meta, tok):
        return str(tok)

    def p_theorem(self, meta, kind, name, statement, block):
        self._declares(name, f"a {kind}")
        steps, end = block
        return TheoremSpec(kind, P.atom_name(name), statement, steps, self._s(meta), end)

    def p_block(self, meta, *steps):
        return (tuple(steps), _kw_end(self.source, meta))

    # -- steps
    def s_fix(self, meta, name):
        self._declares(name, "a state", extra="")
        return Step("fix", self._s(meta), name=str(name))

    def s_assume(self, meta, name, fact):
        self._declares(name, "an assumed fact", extra="")
        return Step("assume", self._s(meta), name=str(name), fact=fact)

    def _with_block(self, kind, meta, name, fact, rest):
        just = block = end = None
        for r in rest:
            if isinstance(r, Justification):
                just = r
            elif isinstance(r, tuple):
                block, end = r
        return Step(kind, self._s(meta), name=name, fact=fact, justification=just, block=block, block_end=end)

    def s_have(self, meta, name, fact, *rest):
        self._declares(name, "a fact", extra="")
        return self._with_block("have", meta, str(name), fact, rest)

    def s_show(self, meta, fact, *rest):
        return self._with_block("show", meta, None, fact, rest)

    def s_cases(self, meta, formula, pos):
        return Step("cases", self._s(meta), formula=formula, position=pos)

    def s_case(self, meta, name):
        return Step("case", self._s(meta), name=str(name))

    def s_obtain(self, meta, index, name, fact, source):
        self._declares(index, "a state", extra="")
        self._declares(name, "a fact", extra="")
        return Step("obtain", self._s(meta), name=str(index), fact=fact, names=(str(name), str(source)))

    def s_induction(self, meta):
        return Step("induction", self._s(meta))

    def s_contradiction(self, meta, a, b):
        return Step("contradiction", self._s(meta), names=(str(a), str(b)))

    def s_sorry(self, meta):
        return Step("sorry", self._s(meta))

    def s_auto(self, meta):
        return Step("auto", self._s(meta))

    def s_ranked(self, meta, modes, measure=()):
        for item in measure:
            if item.theorem is not None:
                raise P._Reject(item.span, "a measure item counts a state formula; `from` names a mode's progress theorem",
                                "write `from NAME` after a mode, before `measure`")
        return Step("ranked", self._s(meta), modes=tuple(modes), measure=tuple(measure))

    def r_items(self, meta, *items):
        return tuple(items)

    def r_item(self, meta, *parts):
        parts = list(parts)
        binder = theorem = None
        if len(parts) >= 3 and not isinstance(parts[0], L.Formula):
            binder = (str(parts[0]), str(parts[1]))
            parts = parts[2:]
        formula = parts[0]
        if len(parts) > 1:
            theorem = str(parts[1])
            if binder is not None:
                raise P._Reject(self._s(meta), "`from NAME` names one theorem, and `for` makes one mode per value",
                                "write each mode with its theorem out")
        return RankedItem(formula, binder, theorem, self._s(meta))

    # -- facts and positions
    def _index(self, meta, tok) -> int:
        """A state number or offset; past :data:`MAX_POSITION_DIGITS` digits it
        is an error (Python would refuse the conversion anyway)."""
        text = str(tok)
        if len(text.lstrip("+-")) > MAX_POSITION_DIGITS:
            raise P._Reject(self._s(meta), f"a position of {len(text)} digits: at most {MAX_POSITION_DIGITS} are read",
                            "a proof names states by i, i + 1, e(i) and e'(i)")
        return int(text)

    def p_fact(self, meta, formula, *positions):
        return FactSpec(formula, tuple(positions), self._s(meta))

    def pos_state(self, meta, name, offset=None):
        return PosSpec(None, str(name), self._index(meta, offset) if offset is not None else 0, self._s(meta))

    def pos_absolute(self, meta, n):
        return PosSpec(None, None, self._index(meta, n), self._s(meta))

    def pos_env(self, meta, which, base):
        index, offset = base
        return PosSpec(which, index, offset, self._s(meta))

    def env_pre(self, meta):
        return "pre"

    def env_post(self, meta, tok=None):
        if tok is not None and str(tok) != "e'":
            raise P._Reject(self._s(meta), f"unknown position {tok}(...)", "positions are i, i+1, e(i) (ε_i) and e'(i) (ε′_i)")
        return "post"

    def base_index(self, meta, name, offset=None):
        return (str(name), self._index(meta, offset) if offset is not None else 0)

    def base_absolute(self, meta, n):
        return (None, self._index(meta, n))

    # -- justifications
    def just_by(self, meta, labels, names=()):
        return Justification("by", labels, names, self._s(meta))

    def just_from(self, meta, names, labels=()):
        return Justification("from", labels, names, self._s(meta))

    def just_auto(self, meta):
        return Justification("auto", span=self._s(meta))

    def p_labels(self, meta, *labels):
        return tuple(f"({x})" for x in labels)

    def p_names(self, meta, *names):
        return tuple(str(n) for n in names)


class _Task:
    def __init__(self, term):
        self.term = term
