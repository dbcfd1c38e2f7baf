"""Every example the QuLog/TeleoR reference manual shows parses.

The code blocks of every page of ../shared/reference/qulog-teleor-refman/ are
extracted and each is read the way the manual means it: a whole program; a
fragment wrapped into one (a condition as a rule body, a type as a macro
definition, an unclosed procedure closed); one term a line; an interpreter
session, whose queries (``| ?? Query.``) are read as rule bodies; or listed
below with the reason it is not TeleoR source.  A block the table does not
name fails the test, so a new manual page cannot be skipped silently."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from tr_proofs.lang.printer import print_module, print_term
from tr_proofs.syntax.parser import parse_program, parse_term

REPO = Path(__file__).resolve().parents[2]


def _manual_dir() -> Path | None:
    candidates = [Path(os.environ["TR_PROOFS_MANUAL"])] if os.environ.get("TR_PROOFS_MANUAL") else []
    candidates += [REPO.parent / "shared" / "reference" / "qulog-teleor-refman",
                   Path("/work/shared/reference/qulog-teleor-refman")]
    return next((c for c in candidates if c.is_dir()), None)


MANUAL = _manual_dir()

#: (page, block number from 0) -> how the block is read: "program", "terms",
#: "session", ("wrap", TEMPLATE with {} for the block or for each line when
#: the template starts with "each:"), or ("not source", REASON)
HOW = {
    ("Arithmetic-Functions-and-Relations.md", 0): "session",
    ("Built-In-Types.md", 0): ("not source", "the subtype order of the built-in types, written as a picture"),
    ("Built-In-Types.md", 1): "session",
    ("Built-In-Types.md", 2): "session",
    ("Built-In-Types.md", 3): "session",
    ("Built-In-Types.md", 4): ("not source", "a type in the curried arrow notation of the text, not QuLog's fun(...) -> T"),
    ("Built-In-Types.md", 5): ("wrap", "each:def t == {}"),
    ("Complex-Conjunctions.md", 0): ("wrap", "q(P) <= {}"),
    ("EBNF-Grammar-for-QuLog-TeleoR.md", 0): ("not source", "the grammar itself (test_grammar_coverage.py covers it)"),
    ("Function-Definitions.md", 0): "program",
    ("Lists.md", 0): "terms",
    ("Relation-Definitions.md", 0): "program",
    ("Semantics-of-Relations.md", 0): "session",
    ("Semantics-of-Relations.md", 1): "program",
    ("Semantics-of-Relations.md", 2): "session",
    ("Semantics-of-Relations.md", 3): "session",
    ("Semantics-of-TeleoR-Procedures.md", 0): "program",
    # the page shows the start of a procedure and ends with `%% ....`
    ("Semantics-of-TeleoR-Procedures.md", 1): ("wrap", "{}\n}}\n"),
    ("Standard-Operators.md", 0): ("not source", "the operator table as Prolog op/3 directives"),
    ("TeleoR-Procedure-Definitions.md", 0): ("not source", "a schema: P1, ..., Pm stand for percept declarations"),
}

#: Session queries that tr-proofs reads differently, with the reason.
QUERIES_NOT_READ = {
    "X = curry(+)(1.3)": "an operator as a bare atom argument (curry(+)); tr-proofs writes it quoted, curry('+')",
    "X = curry(+)(1)": "an operator as a bare atom argument (curry(+)); tr-proofs writes it quoted, curry('+')",
}


def code_blocks(page: Path) -> list[str]:
    return re.findall(r"```\n(.*?)```", page.read_text(encoding="utf-8"), re.S)


def all_blocks() -> list[tuple[str, int, str]]:
    if MANUAL is None:
        return []
    return [(page.name, i, text) for page in sorted(MANUAL.glob("*.md")) for i, text in enumerate(code_blocks(page))]


def session_queries(text: str) -> list[str]:
    """The queries of an interpreter session: ``| ?? Query.`` up to the fullstop
    that ends it (a query may continue over lines)."""
    return [m.group(1).strip() for m in re.finditer(r"^\| \?\? (.*?)\.\s*$", text, re.M | re.S)]


def read_block(page: str, index: int, text: str) -> int:
    """Parse the block as HOW says; the number of pieces parsed."""
    how = HOW[(page, index)]
    where = f"{page} block {index}"
    if how == "program":
        return _program(text, where)
    if how == "terms":
        lines = [line.split("%", 1)[0].strip() for line in text.splitlines()]
        for line in filter(None, lines):
            term = parse_term(line, where)
            assert parse_term(print_term(term)) == term
        return len(list(filter(None, lines)))
    if how == "session":
        queries = session_queries(text)
        for q in queries:
            if q not in QUERIES_NOT_READ:
                _program(f"q__ <= {q}\n", f"{where}: {q}")
        return len(queries)
    kind, template = how
    if kind == "not source":
        return 0
    if template.startswith("each:"):
        lines = [line.strip() for line in text.splitlines() if line.strip()]
        for line in lines:
            _program(template[5:].format(line) + "\n", where)
        return len(lines)
    return _program(template.format(text), where)


def _program(text: str, where: str) -> int:
    items = parse_program(text, where).items
    printed = print_module(items)
    assert parse_program(printed, where).items == items, printed
    return 1


@pytest.mark.skipif(MANUAL is None, reason="the reference manual (../shared/reference) is not on this machine")
def test_every_code_block_of_the_manual_is_listed():
    found = {(page, i) for page, i, _ in all_blocks()}
    assert found == set(HOW), (sorted(found - set(HOW)), sorted(set(HOW) - found))


@pytest.mark.parametrize("page, index, text", all_blocks(), ids=lambda x: x[:40] if isinstance(x, str) else str(x))
def test_every_example_of_the_manual_parses_and_prints_back(page, index, text):
    how = HOW[(page, index)]
    parsed = read_block(page, index, text)
    if isinstance(how, tuple) and how[0] == "not source":
        assert how[1]
    else:
        assert parsed > 0, f"{page} block {index}: nothing was read"


def test_the_queries_not_read_are_really_in_the_manual():
    if MANUAL is None:
        pytest.skip("the reference manual is not on this machine")
    queries = {q for page, i, text in all_blocks() if HOW[(page, i)] == "session" for q in session_queries(text)}
    assert set(QUERIES_NOT_READ) <= queries
