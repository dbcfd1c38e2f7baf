"""Pygments lexers for TeleoR programs and theories (``.tr``, ``.qlg``) and
proof scripts (``.trp``).

The token list is read from the grammar itself (``syntax/teleor.lark`` and,
for scripts, ``syntax/proof.lark``): every quoted literal of the grammar
spelled like a name is a keyword, every other literal an operator or a
punctuation mark, and comments, strings, numbers and names follow the
grammar's own terminals.  Adding a keyword to the grammar adds it here.
The literals are found by scanning the grammar text (cheap, so a Pygments
plug-in lookup does not build the LALR parser); ``tests/editor`` checks them
against the terminals lark compiles.

Registered as ``pygments.lexers`` entry points (aliases ``tr``, ``qlg`` and
``trp``)::

    pygmentize -l trp proofs/turn_regression.trp
"""

from __future__ import annotations

import functools
import re
from importlib import resources

from pygments.lexer import Lexer
from pygments.token import Comment, Error, Keyword, Name, Number, Operator, Punctuation, String, Text

#: a piece of a .lark file: a comment, a string literal, a regular expression, or anything else
_LARK_PIECE = re.compile(r'//[^\n]*|"((?:\\.|[^"\\])*)"i?|/(?:\\.|[^/\\\n])+/[imsx]*|.', re.S)

#: the literals that are words but act as operators of the logic (and the ones spelled as variables)
_OPERATOR_WORDS = frozenset({"not", "or", "mod", "rem", "until", "unless", "always", "eventually", "next",
                             "forall", "exists", "union", "inter", "diff", "in"})

#: the grammar's own regular terminals (teleor.lark), as Pygments token types, in the grammar's priority order
_NAME_START = r"(?<![A-Za-z0-9_'])"
_WORD_END = r"(?![A-Za-z0-9_'])"


def grammar_literals(names: tuple[str, ...]) -> frozenset[str]:
    """Every string literal of the named grammar files (in ``tr_proofs.syntax``), unescaped."""
    found: set[str] = set()
    for name in names:
        text = resources.files("tr_proofs.syntax").joinpath(name).read_text(encoding="utf-8")
        for m in _LARK_PIECE.finditer(text):
            if m.group(1) is not None:
                found.add(re.sub(r"\\(.)", r"\1", m.group(1)))
    return frozenset(found)


def _is_word(lit: str) -> bool:
    return re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", lit) is not None


@functools.lru_cache(maxsize=None)
def _rules(grammars: tuple[str, ...]) -> tuple[re.Pattern, tuple]:
    literals = grammar_literals(grammars)
    words = sorted((w for w in literals if _is_word(w)), key=lambda w: (-len(w), w))
    marks = sorted((s for s in literals if not _is_word(s) and s.strip()), key=lambda s: (-len(s), s))
    # ε′ and the like are words of the notation, not marks
    symbol_words = [s for s in marks if s[0].isalpha()]
    marks = [s for s in marks if not s[0].isalpha()]
    parts = [
        ("ws", r"\s+", Text.Whitespace),
        ("comment", r"%[^\n]*", Comment.Single),
        ("block", r"/\*[\s\S]*?\*/", Comment.Multiline),
        ("string", r'"(?:\\.|[^"\\])*"', String.Double),
        ("atom", r"'(?:\\.|[^'\\\n])*'", String.Single),
        ("float", r"[0-9]+\.[0-9]+(?:[eE][-+]?[0-9]+)?|[0-9]+[eE][-+]?[0-9]+", Number.Float),
        ("int", r"[0-9]+", Number.Integer),
        ("opword", _NAME_START + "(?:" + "|".join(re.escape(w) for w in words if w in _OPERATOR_WORDS or w.isupper()) + ")" + _WORD_END, Operator.Word),
        ("keyword", _NAME_START + "(?:" + "|".join(re.escape(w) for w in words) + ")" + _WORD_END, Keyword),
        ("symword", "|".join(re.escape(w) for w in symbol_words) or r"(?!x)x", Keyword),
        ("primed", r"[a-z][A-Za-z0-9_]*'", Name),
        ("var", r"[A-Z_][A-Za-z0-9_]*", Name.Variable),
        ("name", r"[a-z][A-Za-z0-9_]*", Name),
        ("punct", r"[()\[\]{},;.]", Punctuation),
        ("mark", "|".join(re.escape(s) for s in marks), Operator),
    ]
    pattern = re.compile("|".join(f"(?P<{key}>{rx})" for key, rx, _ in parts))
    return pattern, tuple((key, tok) for key, _, tok in parts)


class _GrammarLexer(Lexer):
    """Tokens by the grammar's literals and terminals; a character no rule
    matches is an ``Error`` token (one character, then lexing goes on)."""

    grammars: tuple[str, ...] = ("teleor.lark",)

    def get_tokens_unprocessed(self, text):
        pattern, kinds = _rules(self.grammars)
        token_of = dict(kinds)
        pos = 0
        while pos < len(text):
            m = pattern.match(text, pos)
            if m is None or m.end() == pos:
                yield pos, Error, text[pos]
                pos += 1
                continue
            yield pos, token_of[m.lastgroup], m.group()
            pos = m.end()


class TeleoRLexer(_GrammarLexer):
    """TeleoR and QuLog programs and tr-proofs theories."""

    name = "TeleoR"
    aliases = ["tr", "qlg", "teleor"]
    filenames = ["*.tr", "*.qlg"]
    mimetypes = ["text/x-teleor"]
    grammars = ("teleor.lark",)


class TrProofLexer(_GrammarLexer):
    """tr-proofs proof scripts."""

    name = "tr-proofs script"
    aliases = ["trp"]
    filenames = ["*.trp"]
    mimetypes = ["text/x-tr-proof"]
    grammars = ("teleor.lark", "proof.lark")
