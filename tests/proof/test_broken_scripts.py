"""The broken-script catalogue (tests/catalogue.py, BROKEN_SCRIPTS): each
mistake gives exactly one error, at its line, with the caret on the bad token
and a did-you-mean where there is a near name; the steps that depend on the
failed one are not reported as errors of their own, and no enclosing goal is
given up for it."""

from __future__ import annotations

import shutil

import pytest

from tr_proofs.diagnostics import InputError

from catalogue import BROKEN_SCRIPTS, BrokenScript, THEORIES
from tr_proofs.cli import main
from tr_proofs.proof.checker import check_script


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    root = tmp_path_factory.mktemp("project")
    shutil.copytree(THEORIES, root / "theories")
    return root


@pytest.fixture(scope="module")
def checked(project):
    """The check of a broken script, once per module (each is a replay of a whole proof)."""
    done: dict = {}

    def check(broken: BrokenScript):
        if broken.name not in done:
            path = broken.write(project)
            try:
                done[broken.name] = (path, check_script(str(path)))
            except InputError as exc:  # a name that does not resolve: bad input, before any step
                done[broken.name] = (path, Unresolved(exc.diagnostics))
        return done[broken.name]
    return check


class Unresolved:
    """What check_script says of a script whose formulas do not resolve: its
    errors (it raises them as InputError, exit 2)."""

    def __init__(self, errors):
        self.errors = list(errors)

    def ok(self) -> bool:
        return False


#: the mistakes in a formula's names: bad input (exit 2), reported before any step runs
UNRESOLVED = ("procedure_typo", "env_typo")


def line_of(text: str, fragment: str) -> int:
    for n, line in enumerate(text.splitlines(), start=1):
        if fragment in line:
            return n
    raise AssertionError(f"{fragment!r} is not in the script")


@pytest.mark.parametrize("broken", BROKEN_SCRIPTS, ids=lambda b: b.name)
def test_each_mistake_is_one_error_at_its_line_with_the_caret_on_the_bad_token(checked, broken: BrokenScript):
    path, result = checked(broken)
    text = path.read_text()
    assert not result.ok()
    assert len(result.errors) == 1, [d.render() for d in result.errors]
    error = result.errors[0]
    line = line_of(text, broken.line)
    assert error.span.line == line, error.render()
    assert broken.message in error.message, error.render()
    source_line = text.splitlines()[line - 1]
    assert source_line[error.span.column - 1:].startswith(broken.caret), error.render()
    if broken.did_you_mean is not None:
        assert f"did you mean {broken.did_you_mean}?" in (error.hint or ""), error.render()


# the mistakes whose step table was garbled before (a failed step printed twice, or as `have   `)
GARBLED = [b for b in BROKEN_SCRIPTS if b.name in ("missing_case", "procedure_typo", "obtain_shape", "env_typo")]


@pytest.mark.parametrize("broken", GARBLED, ids=lambda b: b.name)
def test_the_step_table_is_never_garbled(project, broken: BrokenScript, capsys):
    path = broken.write(project)
    code = main(["check", str(path)])
    out = capsys.readouterr().out
    assert code == (2 if broken.name in UNRESOLVED else 1)
    for row in out.splitlines():
        if row.strip()[:1].isdigit():
            kind = row.split()[2]
            assert row.count(f"{kind} ") <= 1 or kind in ("show",), row  # never `have a: have a: ...`
            assert not row.rstrip().endswith(kind) and f"{kind}   (" not in row, row  # never an empty `have   `


def test_a_failed_obtain_admits_only_itself(checked):
    # the steps after the wrong obtain are checked with the hit as written
    broken = next(b for b in BROKEN_SCRIPTS if b.name == "obtain_shape")
    _, result = checked(broken)
    steps = result.theorems[0].steps
    after = [s for s in steps if s.line > result.errors[0].span.line]
    assert all(s.status == "ok" for s in after), [(s.line, s.status, s.message) for s in after if s.status != "ok"]
    assert any(s.kind == "contradiction" and s.status == "ok" for s in after)  # the second case still checked


def test_a_missing_case_skips_its_cases_and_names_both(checked):
    broken = next(b for b in BROKEN_SCRIPTS if b.name == "missing_case")
    _, result = checked(broken)
    message = result.errors[0].message
    assert "case 1 is F not active(get_close_to(bottle), 2) at i" in message and "case 2 is G active(" in message
    first = result.theorems[0]
    assert {s.status for s in first.steps if s.line > result.errors[0].span.line} == {"skipped"}
    assert result.theorems[1].status == "proved"  # the next theorem is checked as usual
