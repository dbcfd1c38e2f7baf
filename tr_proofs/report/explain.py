"""A checked proof as a derivation a student can follow, in the paper's notation.

Each step of the replayed script becomes a numbered line: what it establishes,
written the way Section 4.3 of the paper writes it (β_i ⊨ …, ε′_i ⊨ …,
τ_j ⊨ …), and its justification: the rule, the earlier lines it uses, and the
assumptions Z3 actually needed ("by (1) and (2)"), with a note when a cited
assumption was not needed.  Three renderings: Unicode text, Markdown, and a
standalone LaTeX document.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Optional

from ..kernel.sequent import ENV, Fact, OrFact, Pos
from ..lang import ast as A
from ..lang.printer import print_condition, print_formula, print_term
from ..lang import formula as L
from ..logic.theory import ACTION, FRAME

BELIEF = (L.Bel, L.Do, L.Active)


@dataclass
class Line:
    number: Optional[int]
    depth: int
    claim: str  # plain Unicode
    claim_latex: str
    justification: str
    justification_latex: str
    status: str
    note: str = ""
    heading: bool = False  # a case heading or the like, unnumbered


@dataclass
class Derivation:
    name: str
    kind: str
    statement: str
    statement_latex: str
    status: str
    lines: list[Line] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)


def _label_words(labels: list[str]) -> str:
    words = []
    for lab in labels:
        if lab == ACTION:
            words.append("the Action formula")
        elif lab == FRAME:
            words.append("the frame")
        else:
            words.append(lab)
    if not words:
        return ""
    if len(words) == 1:
        return words[0]
    return ", ".join(words[:-1]) + " and " + words[-1]


def _only_beliefs(f: L.Formula) -> bool:
    parts = list(L.subformulas(f))
    return any(isinstance(g, BELIEF) for g in parts) and not any(isinstance(g, (L.Prop, L.Compare)) for g in parts)


def _subscript(pos: Pos) -> str:
    if pos.index is None:
        base = str(pos.offset)
    else:
        base = pos.index + (f"+{pos.offset}" if pos.offset else "")
    return base


def where(fact: Fact, unicode: bool = True) -> str:
    """β_i, ε′_{j+1}, τ_i: the structure a fact is about."""
    pos = fact.pos
    sub = _subscript(pos)
    if pos.seq == ENV:
        return ("ε′" if pos.half else "ε") + "_" + (sub if len(sub) == 1 else "{" + sub + "}")
    if L.is_temporal(fact.formula):
        letter = "τ"
    elif _only_beliefs(fact.formula):
        letter = "β"
    else:
        letter = "τ"
    return letter + "_" + (sub if len(sub) == 1 else "{" + sub + "}")


def where_latex(fact: Fact) -> str:
    pos = fact.pos
    sub = _subscript(pos)
    if pos.seq == ENV:
        return ("\\varepsilon'" if pos.half else "\\varepsilon") + "_{" + sub + "}"
    letter = "\\tau" if (L.is_temporal(fact.formula) or not _only_beliefs(fact.formula)) else "\\beta"
    return letter + "_{" + sub + "}"


def untyped(f: L.Formula) -> L.Formula:
    """The formula as the paper writes it: without the types the resolver
    inferred for quantified variables (∃D, R rather than ∃D: dist, R: dir)."""
    from dataclasses import fields, replace

    changes = {}
    if isinstance(f, (L.Forall, L.Exists)):
        changes["vars"] = tuple(replace(v, type=None) for v in f.vars)
    for fl in fields(f):
        v = getattr(f, fl.name)
        if isinstance(v, L.Formula):
            changes[fl.name] = untyped(v)
    return replace(f, **changes) if changes else f


class Renderer:
    def __init__(self, result, checker_definitions: dict[str, L.Formula]):
        self.result = result
        self.definitions = checker_definitions

    def abbreviate(self, f: L.Formula) -> L.Formula:
        return untyped(L.abbreviate(f, self.definitions))

    def claim(self, fact) -> tuple[str, str]:
        if isinstance(fact, OrFact):
            parts = [self.claim(f) for f in fact.facts]
            return " or ".join(p[0] for p in parts), " \\text{ or } ".join(p[1] for p in parts)
        f = self.abbreviate(fact.formula)
        return f"{where(fact)} ⊨ {print_formula(f, unicode=True)}", f"{where_latex(fact)} \\models {latex_formula(f)}"

    def derivations(self) -> list[Derivation]:
        out = []
        for t in self.result.theorems:
            d = Derivation(t.name, t.kind, print_formula(self.abbreviate(t.statement), unicode=True),
                           latex_formula(self.abbreviate(t.statement)), t.status,
                           labels=list(t.theorem.labels) if t.theorem else [])
            numbers: dict[str, int] = {}
            n = 0
            for s in t.steps:
                if s.half:
                    # G introduction over the environment sequence proves φ at two positions per j
                    text = s.half[0].upper() + s.half[1:]
                    d.lines.append(Line(None, s.depth, text + ":", _latex_text(text + ":"), "", "", s.status, heading=True))
                line = self._line(s, numbers, n)
                if line.number is not None:
                    n = line.number
                    if s.name and s.kind in ("have", "assume", "obtain"):
                        numbers[s.name] = n
                if s.kind == "case" and s.name:
                    numbers[s.name] = -1 if "case 1" in s.rule else -2
                d.lines.append(line)
            out.append(d)
        return out

    def _refs(self, names: list[str], numbers: dict[str, int]) -> str:
        refs = []
        for nm in names:
            k = numbers.get(nm)
            if k is None:
                refs.append(nm)
            elif k < 0:
                refs.append(f"the hypothesis of case {-k} ({nm})")
            else:
                refs.append(str(k))
        return ", ".join(refs)

    def _line(self, s, numbers: dict[str, int], n: int) -> Line:
        status = s.status
        uses = self._refs(s.hyps_used, numbers) if s.hyps_used else ""
        labels = _label_words(s.labels_used)
        not_needed = [lab for lab in s.cited if lab not in s.labels_used]
        note = ""
        if not_needed and s.status == "ok" and s.rule.startswith("local"):
            note = f"cited but not needed: {_label_words(not_needed)}"
        if s.warning:
            note = "; ".join(x for x in (note, "warning: " + s.warning) if x)
        if s.status == "failed":
            note = "FAILED: " + s.message.split("\n")[0]
        if s.kind == "fix":
            text = f"Consider an arbitrary index {s.name} ({s.fact_text})."
            return Line(n + 1, s.depth, text, f"\\text{{Consider an arbitrary index }} {_latex_ident(s.name)} \\geq {_latex_bound(s.fact_text)}",
                        "G introduction", "G introduction", status, note)
        if s.kind == "assume":
            c, cl = self.claim(s.fact)
            return Line(n + 1, s.depth, f"Assume {c}.", f"\\text{{Assume }} {cl}", "hypothesis", "hypothesis", status, note)
        if s.kind == "cases":
            c, cl = self.claim(s.fact) if s.fact is not None else (s.fact_text, _latex_text(s.fact_text))
            return Line(n + 1, s.depth, f"Either {c}.", "\\text{Either }" + cl, "excluded middle", "excluded middle", status, note)
        if s.kind == "case":
            c, cl = self.claim(s.fact) if s.fact is not None else ("", "")
            which = "Case 1" if "case 1" in s.rule else "Case 2"
            return Line(None, s.depth, f"{which} ({s.name}): {c}.", f"\\text{{{which} ({_latex_text(s.name)}): }} {cl}", "", "", status, note, heading=True)
        if s.kind == "obtain":
            c, cl = self.claim(s.fact)
            bound = s.fact_text.split(":")[0]
            src = self._refs(s.hyps_used, numbers)
            return Line(n + 1, s.depth, f"For some {bound}: {c}.", f"\\text{{For some }} {_latex_bound_expr(bound)}: {cl}",
                        f"from {src} (F elimination)", _latex_text(f"from {src} (F elimination)"), status, note)
        if s.kind == "contradiction":
            return Line(n + 1, s.depth, "Contradiction.", "\\text{Contradiction.}",
                        f"{self._refs(s.hyps_used, numbers)} ({s.rule})", _latex_text(f"{self._refs(s.hyps_used, numbers)} ({s.rule})"), status, note)
        if s.kind == "induction":
            if len(s.subgoals) == 2:
                (b, bl), (st, stl) = self.claim(s.subgoals[0]), self.claim(s.subgoals[1])
                return Line(n + 1, s.depth, f"By induction, it suffices that {b} and {st}.",
                            f"\\text{{By induction, it suffices that }} {bl} \\text{{ and }} {stl}", "induction", "induction", status, note)
            return Line(n + 1, s.depth, f"By induction: {s.fact_text}.", _latex_text(f"By induction: {s.fact_text}."), "induction", "induction", status, note)
        if s.kind in ("have", "show", "sorry", "auto", "qed"):
            if s.fact is None:
                text = s.fact_text or s.message.split("\n")[0]
                return Line(n + 1, s.depth, text, _latex_text(text), s.rule, _latex_text(s.rule), status, note)
            c, cl = self.claim(s.fact)
            just = self._justification(s, uses, labels)
            prefix = "Hence " if s.kind == "show" else ""
            return Line(n + 1, s.depth, prefix + c, ("\\text{Hence }" if prefix else "") + cl, just, _latex_text(just), status, note)
        return Line(n + 1, s.depth, s.fact_text or s.text, _latex_text(s.fact_text or s.text), s.rule, _latex_text(s.rule), status, note)

    def _justification(self, s, uses: str, labels: str) -> str:
        if s.status == "sorry" or s.rule == "sorry":
            return "sorry (admitted, not proved)"
        parts = []
        if uses:
            parts.append(f"from {uses}")
        if labels:
            parts.append(f"by {labels}")
        rule = s.rule
        if rule.startswith("local"):
            return " ".join(parts) or "by Z3"
        if rule == "proof block":
            return "shown below"
        if rule.startswith("("):
            return " ".join(parts) + f" ({rule})"
        return (" ".join(parts) + f" ({rule})").strip()


# ------------------------------------------------------------------ renderings


def render_text(derivations: list[Derivation], result) -> str:
    out = [f"{result.path}: the derivations, checked against {result.theory_path} (task {result.task})", ""]
    defs = getattr(result, "definitions", {})
    for d in derivations:
        out.append(f"{d.kind.capitalize()} {d.name}. {d.statement}")
        if defs:
            out.append("  where " + "; ".join(f"{k} stands for {print_formula(untyped(v), unicode=True)}" for k, v in defs.items()))
        out.append("Proof.")
        width = max((len("   " * ln.depth + ln.claim) for ln in d.lines if not ln.heading), default=40)
        width = min(width, 78)
        for ln in d.lines:
            pad = "   " * ln.depth
            if ln.heading:
                out.append(f"      {pad}{ln.claim}")
                continue
            num = f"{ln.number:3d}." if ln.number is not None else "    "
            body = f"{pad}{ln.claim}"
            just = f"   [{ln.justification}]" if ln.justification else ""
            out.append(f"  {num} {body.ljust(width)}{just}")
            if ln.note:
                out.append(f"       {pad}  ({ln.note})")
        end = "∎" if d.status == "proved" else f"({d.status})"
        used = f" Assumptions used: {_label_words(d.labels)}." if d.labels else ""
        out.append(f"  {end}{used}")
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def render_markdown(derivations: list[Derivation], result) -> str:
    out = [f"# Derivations of `{result.path}`", "", f"Checked against `{result.theory_path}`, task `{result.task}`.", ""]
    defs = getattr(result, "definitions", {})
    if defs:
        out.append("Where " + "; ".join(f"`{k}` stands for {print_formula(untyped(v), unicode=True)}" for k, v in defs.items()) + ".")
        out.append("")
    for d in derivations:
        out.append(f"## {d.kind.capitalize()} `{d.name}`")
        out.append("")
        out.append(f"**{d.statement}**")
        out.append("")
        # a sub-step nests under the list item of its parent line: indented by
        # the width of each enclosing item's marker ("9. " is 3, "13. " is 4)
        widths: list[int] = []  # marker widths of the enclosing items, outermost first
        last_width = 0
        depth_now = 0
        for ln in d.lines:
            if ln.depth > depth_now:
                widths.append(last_width)
                out.append("")  # a list that does not start at 1 interrupts no paragraph: a blank line first
            while len(widths) > ln.depth:
                widths.pop()
            depth_now = ln.depth
            indent = " " * sum(widths)
            if ln.heading:
                out.append(f"{indent}- *{ln.claim}*")
                last_width = 2
                continue
            just = f" — *{ln.justification}*" if ln.justification else ""
            note = f" ({ln.note})" if ln.note else ""
            marker = f"{ln.number}. "
            out.append(f"{indent}{marker}{ln.claim}{just}{note}")
            last_width = len(marker)
        used = f" Assumptions used: {_label_words(d.labels)}." if d.labels else ""
        out.append("")
        out.append(("∎" if d.status == "proved" else f"*{d.status}*") + used)
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def render_latex(derivations: list[Derivation], result) -> str:
    out = [
        "\\documentclass[11pt]{article}",
        "\\usepackage[utf8]{inputenc}",
        "\\usepackage{amsmath,amssymb}",
        "\\usepackage[margin=2cm]{geometry}",
        "\\begin{document}",
        f"\\section*{{Derivations of \\texttt{{{_tex_escape(result.path)}}}}}",
        f"Checked against \\texttt{{{_tex_escape(result.theory_path)}}}, task \\texttt{{{_tex_escape(result.task)}}}.",
        "",
    ]
    defs = getattr(result, "definitions", {})
    if defs:
        out.append("Where " + "; ".join(f"${_latex_ident(k)} = {latex_formula(v)}$" for k, v in defs.items()) + ".")
        out.append("")
    for d in derivations:
        out.append(f"\\subsection*{{{_tex_escape(d.kind.capitalize())} {_tex_escape(d.name)}}}")
        out.append(f"\\[ {d.statement_latex} \\]")
        out.append("\\begin{enumerate}")
        out.append("\\setlength{\\itemsep}{2pt}")
        for ln in d.lines:
            hspace = f"\\hspace*{{{1.5 * ln.depth}em}}" if ln.depth else ""
            if ln.heading:
                out.append(f"\\item[] {hspace}\\emph{{${ln.claim_latex}$}}")
                continue
            just = f" \\hfill [{ln.justification_latex}]" if ln.justification else ""
            note = f"\\\\ {hspace}\\small{{({_tex_escape(ln.note)})}}" if ln.note else ""
            out.append(f"\\item {hspace}${ln.claim_latex}${just}{note}")
        out.append("\\end{enumerate}")
        used = f" Assumptions used: {_tex_escape(_label_words(d.labels))}." if d.labels else ""
        out.append(("$\\blacksquare$" if d.status == "proved" else f"\\emph{{{d.status}}}") + used)
        out.append("")
    out.append("\\end{document}")
    return "\n".join(out) + "\n"


# ------------------------------------------------------------ LaTeX formulas

_TEX = {"\\": "\\textbackslash{}", "_": "\\_", "%": "\\%", "$": "\\$", "#": "\\#", "&": "\\&", "{": "\\{", "}": "\\}", "^": "\\^{}", "~": "\\~{}"}


_PAPER_POS = re.compile(r"(ε′|ε|β|τ)_(\{[^}]*\}|[A-Za-z0-9]+)")
_POS_TEX = {"ε′": "\\varepsilon'", "ε": "\\varepsilon", "β": "\\beta", "τ": "\\tau"}


def _tex_escape(text: str) -> str:
    """Text for a LaTeX text run: special characters escaped, the paper's
    positions (ε′_i, ε_{j+1}, β_j) as math (no stray prime, no visible _)."""
    out, at = [], 0
    for m in _PAPER_POS.finditer(text):
        out.append(_tex_escape_plain(text[at:m.start()]))
        sub = m.group(2).strip("{}")
        out.append(f"${_POS_TEX[m.group(1)]}_{{{sub}}}$")
        at = m.end()
    out.append(_tex_escape_plain(text[at:]))
    return "".join(out)


def _tex_escape_plain(text: str) -> str:
    text = "".join(_TEX.get(c, c) for c in text)
    for u, t in (("⊨", "$\\models$"), ("¬", "$\\neg$"), ("∧", "$\\wedge$"), ("∨", "$\\vee$"), ("⇒", "$\\Rightarrow$"),
                 ("≥", "$\\geq$"), ("∃", "$\\exists$"), ("∀", "$\\forall$"), ("′", "'"), ("ε", "$\\varepsilon$"), ("β", "$\\beta$"),
                 ("τ", "$\\tau$"), ("∎", "$\\blacksquare$"), ("—", "--")):
        text = text.replace(u, t)
    return text


def _latex_text(text: str) -> str:
    return "\\text{" + _tex_escape(text) + "}"


def _latex_ident(name: str) -> str:
    return "\\mathit{" + name.replace("_", "\\_") + "}"


def _latex_bound(text: str) -> str:
    # "i ≥ e(i)" style texts from the checker: keep the part after ≥
    part = text.split("≥")[-1].strip()
    return _latex_pos_text(part)


def _latex_bound_expr(text: str) -> str:
    if "≥" in text:
        a, b = text.split("≥", 1)
        return f"{_latex_ident(a.strip())} \\geq {_latex_pos_text(b.strip())}"
    return _latex_text(text)


def _latex_pos_text(text: str) -> str:
    if text.startswith("e'("):
        return "\\varepsilon'_{" + text[3:-1] + "}"
    if text.startswith("e("):
        return "\\varepsilon_{" + text[2:-1] + "}"
    return _latex_ident(text) if text and text[0].isalpha() else text


def _latex_name(name: str, printed: str) -> str:
    """An atom or functor: italic when it is a plain name; a quoted atom
    (``'50% off'``) as typewriter text, every TeX special character escaped."""
    if name and all(c.isascii() and (c.isalnum() or c == "_") for c in name):
        return "\\mathit{" + name.replace("_", "\\_") + "}"
    return "\\texttt{" + _tex_escape(printed) + "}"


def latex_term(t: A.Term) -> str:
    if isinstance(t, L.EnvRef):
        return _latex_ident(t.name) + ("'" if t.primed else "")
    if isinstance(t, A.Var):
        return t.name if len(t.name) == 1 else _latex_ident(t.name)
    if isinstance(t, A.Atom):
        return _latex_name(t.name, print_term(t))
    if isinstance(t, A.Num):
        return print_term(t)
    if isinstance(t, A.Compound):
        return _latex_name(t.functor, print_term(A.Atom(t.functor))) + "(" + ", ".join(latex_term(a) for a in t.args) + ")"
    if isinstance(t, (A.BinOp, A.UnOp)):
        return _sympy_latex(t)
    return "\\texttt{" + _tex_escape(print_term(t)) + "}"


def _sympy_latex(t: A.Term) -> str:
    """Arithmetic through sympy (imported only here: it is slow to load)."""
    import sympy

    symbols: dict[str, object] = {}

    def conv(x):
        if isinstance(x, A.Num):
            return sympy.Rational(x.value.numerator, x.value.denominator)
        if isinstance(x, (A.Var, L.EnvRef, A.Atom)):
            name = getattr(x, "name")
            key = name + ("'" if getattr(x, "primed", False) else "")
            if key not in symbols:
                symbols[key] = sympy.Symbol(key.replace("_", "\\_"))
            return symbols[key]
        if isinstance(x, A.BinOp):
            a, b = conv(x.left), conv(x.right)
            return {"+": a + b, "-": a - b, "*": a * b, "/": a / b}.get(x.op, sympy.Symbol("?"))
        if isinstance(x, A.UnOp) and x.op == "-":
            return -conv(x.arg)
        return sympy.Symbol(print_term(x))

    return sympy.latex(conv(t), mul_symbol="dot")


_CMP = {"=": "=", "\\=": "\\neq", "<": "<", ">": ">", "=<": "\\leq", ">=": "\\geq"}


def latex_formula(f: L.Formula, prec: int = 0) -> str:
    def wrap(text: str, p: int) -> str:
        return f"({text})" if p < prec else text

    if isinstance(f, L.BoolConst):
        return "\\top" if f.value else "\\bot"
    if isinstance(f, L.Prop):
        return _latex_ident(f.name) + ("'" if f.primed else "")
    if isinstance(f, L.Compare):
        return wrap(f"{latex_term(f.left)} {_CMP[f.op]} {latex_term(f.right)}", 9)
    if isinstance(f, L.Bel):
        q = f.query
        if isinstance(q, A.Query):
            return "\\mathbf{bel}\\ " + latex_term(q.term)
        return "\\mathbf{bel}\\ (\\texttt{" + _tex_escape(print_condition(q)) + "})"
    if isinstance(f, L.Do):
        return "\\mathbf{do}\\ " + latex_term(f.action)
    if isinstance(f, L.Active):
        return f"\\mathit{{active}}({latex_term(f.call)}, {f.rule})"
    if isinstance(f, L.Not):
        return wrap("\\neg " + latex_formula(f.arg, 8), 8)
    for cls, sym in ((L.Always, "\\mathbf{G}"), (L.Eventually, "\\mathbf{F}"), (L.Next, "\\mathbf{X}")):
        if isinstance(f, cls):
            return wrap(sym + "\\," + latex_formula(f.arg, 8), 8)
    if isinstance(f, (L.Until, L.Unless)):
        sym = "\\mathbin{\\mathcal{U}}" if isinstance(f, L.Until) else "\\mathbin{\\mathcal{W}}"
        return wrap(f"{latex_formula(f.left, 8)} {sym} {latex_formula(f.right, 7)}", 7)
    if isinstance(f, L.And):
        return wrap(f"{latex_formula(f.left, 6)} \\wedge {latex_formula(f.right, 6)}", 6)
    if isinstance(f, L.Or):
        return wrap(f"{latex_formula(f.left, 5)} \\vee {latex_formula(f.right, 5)}", 5)
    if isinstance(f, L.Implies):
        return wrap(f"{latex_formula(f.left, 5)} \\Rightarrow {latex_formula(f.right, 4)}", 4)
    if isinstance(f, L.Iff):
        return wrap(f"{latex_formula(f.left, 4)} \\Leftrightarrow {latex_formula(f.right, 4)}", 3)
    if isinstance(f, L.Entails):
        return wrap(f"{latex_formula(f.left, 3)} \\vdash {latex_formula(f.right, 3)}", 2)
    if isinstance(f, (L.Forall, L.Exists)):
        q = "\\forall" if isinstance(f, L.Forall) else "\\exists"
        names = ", ".join(v.name for v in f.vars)
        return wrap(f"{q} {names}.\\ {latex_formula(f.body, 0)}", 1)
    return "\\texttt{" + _tex_escape(print_formula(f)) + "}"
