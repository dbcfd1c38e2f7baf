"""Proof scripts (``.trp``): their parser (the AST is :mod:`.script_tree`, the
transformer :mod:`.script_syntax`, imported only when a script is parsed).

The grammar is ``tr_proofs/syntax/proof.lark``, appended to the TeleoR
grammar, so formulas, labels and terms are the theory files' own.  Every node
keeps its span, so that a failing step is reported at its line.
"""

from __future__ import annotations

from ..diagnostics import Diagnostic, InputError, Source, Span
from ..syntax.astcache import cached as cached_tree
from ..syntax.sources import START_SYMBOLS, read_source
from .script_tree import (MAX_POSITION_DIGITS, Definition, FactSpec, Justification, PosSpec, ProofScript,  # noqa: F401
                          ScriptImport, Step, TheoremSpec)


STARTS = START_SYMBOLS + ("proof_script",)


def parse_script_text(text: str, path: str = "<script>") -> ProofScript:
    from lark.exceptions import UnexpectedInput

    from ..syntax import parser as P
    from .script_syntax import ScriptToAst

    source = Source(path, text)
    parser = P.lark_parser("proof.lark", STARTS)
    try:
        tree = P.run_parser(parser, text, "proof_script")
    except UnexpectedInput as exc:
        raise InputError(P._explain(exc, source, "proof_script", parser)) from None
    theory_path, theory_span, task, items, imports = P.transform(tree, source, ScriptToAst)
    return ProofScript(path, theory_path, theory_span, task, items, source, imports)


def parse_script_file(path: str) -> ProofScript:
    source = read_source(path, (".trp",))
    if not source.text.strip():
        raise InputError(Diagnostic("error", "the file is empty", Span.point(source, 1, 1)))
    # an unchanged script's tree is read back, not parsed again (syntax/astcache.py)
    return cached_tree(source.text, path, "proof_script", ProofScript, lambda: parse_script_text(source.text, path))
