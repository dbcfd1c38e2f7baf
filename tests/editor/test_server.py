"""The language server end to end (pytest-lsp drives a real ``tr-prove lsp``
process): the paper's proof checks clean, an edited step shows the command
line's error at its position and is cleared when fixed, a hover on a proof
line shows the goal, names go to their declarations, a theory's lint errors
come and go, and document symbols list the script's items."""

from __future__ import annotations

import asyncio
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import pytest_lsp
from lsprotocol import types as T
from pytest_lsp import ClientServerConfig, LanguageClient

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "proofs" / "turn_regression.trp"
THEORY = REPO / "theories" / "bottle_robot.tr"
STEP = "  have spins: spinning at e'(i) by (1), (2)"
BROKEN = "  have spins: spinning at e'(i) by (1)"
WAIT = 600  # seconds: the first check of the paper's proof on a loaded machine

ENV = dict(os.environ, PYTHONPATH=str(REPO))


# one server for the module: the paper's proof is checked cold once
@pytest_lsp.fixture(scope="module", config=ClientServerConfig(server_command=[sys.executable, "-m", "tr_proofs.cli", "lsp"], server_env=ENV))
async def client(lsp_client: LanguageClient):
    await lsp_client.initialize_session(T.InitializeParams(
        capabilities=T.ClientCapabilities(window=T.WindowClientCapabilities(work_done_progress=True)),
        root_uri=REPO.as_uri()))
    yield
    await lsp_client.shutdown_session()


async def diagnostics_for(client: LanguageClient, uri: str, want=lambda ds: True) -> list[T.Diagnostic]:
    async def wait():
        while True:
            params = await client.wait_for_notification(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
            if params.uri == uri and want(params.diagnostics):
                return list(params.diagnostics)
    return await asyncio.wait_for(wait(), WAIT)


def open_doc(client: LanguageClient, path: Path, language: str) -> str:
    uri = path.as_uri()
    client.text_document_did_open(T.DidOpenTextDocumentParams(
        T.TextDocumentItem(uri=uri, language_id=language, version=1, text=path.read_text(encoding="utf-8"))))
    return uri


def change(client: LanguageClient, uri: str, version: int, text: str) -> None:
    client.text_document_did_change(T.DidChangeTextDocumentParams(
        text_document=T.VersionedTextDocumentIdentifier(uri=uri, version=version),
        content_changes=[T.TextDocumentContentChangeWholeDocument(text=text)]))


def command_line_errors(tmp_path: Path, text: str) -> list[dict]:
    """What `tr-prove check --json` says of ``text`` as the paper's script."""
    shutil.copytree(REPO / "theories", tmp_path / "theories")
    (tmp_path / "proofs").mkdir()
    script = tmp_path / "proofs" / SCRIPT.name
    script.write_text(text, encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "tr_proofs.cli", "check", "--json", "--no-cache", str(script)],
                          env=ENV, capture_output=True, text=True, timeout=WAIT)
    return json.loads(done.stdout)["errors"]


@pytest.mark.asyncio(loop_scope="module")
async def test_the_paper_proof_edited_broken_and_fixed(client: LanguageClient, tmp_path):
    text = SCRIPT.read_text(encoding="utf-8")
    assert STEP in text
    uri = open_doc(client, SCRIPT, "trp")
    # the check runs off the protocol's loop: a request is answered before its diagnostics come
    await client.text_document_hover_async(T.HoverParams(
        text_document=T.TextDocumentIdentifier(uri=uri), position=T.Position(0, 0)))
    assert uri not in client.diagnostics
    assert await diagnostics_for(client, uri) == []
    # progress was reported for the check
    assert client.progress_reports

    broken = text.replace(STEP, BROKEN)
    change(client, uri, 2, broken)
    diags = await diagnostics_for(client, uri, lambda ds: len(ds) > 0)
    line = text[:text.index(STEP)].count("\n")  # 0-based
    errors = [d for d in diags if d.severity == T.DiagnosticSeverity.Error]
    assert errors and errors[0].range.start.line == line
    # the same message and position as the command line
    cli = command_line_errors(tmp_path, broken)
    assert [(e["line"] - 1, e["column"] - 1, e["message"]) for e in cli] == \
        [(d.range.start.line, d.range.start.character, d.message.split("\nhint: ")[0]) for d in errors]

    # a hover on the proof line shows the goal there
    hover = await client.text_document_hover_async(T.HoverParams(
        text_document=T.TextDocumentIdentifier(uri=uri), position=T.Position(line, 3)))
    assert hover is not None and "⊢" in hover.contents.value and "turning" in hover.contents.value

    change(client, uri, 3, text)
    assert await diagnostics_for(client, uri, lambda ds: len(ds) == 0) == []


@pytest.mark.asyncio(loop_scope="module")
async def test_definitions_hover_on_names_and_symbols(client: LanguageClient):
    text = SCRIPT.read_text(encoding="utf-8")
    uri = open_doc(client, SCRIPT, "trp")
    await diagnostics_for(client, uri)
    lines = text.split("\n")

    def position(needle: str, offset: int = 1) -> T.Position:
        n, col = next((n, l.index(needle)) for n, l in enumerate(lines) if needle in l and not l.lstrip().startswith("%"))
        return T.Position(n, col + offset)

    # a define, used in a theorem
    loc = await client.text_document_definition_async(T.DefinitionParams(
        text_document=T.TextDocumentIdentifier(uri=uri), position=position("F sees_bottle", 3)))
    assert loc.uri == uri and lines[loc.range.start.line].startswith("define sees_bottle")
    # an assumption's label: in the theory, across the script's theory line
    loc = await client.text_document_definition_async(T.DefinitionParams(
        text_document=T.TextDocumentIdentifier(uri=uri), position=position("(5)")))
    theory_lines = THEORY.read_text(encoding="utf-8").split("\n")
    assert loc.uri == THEORY.as_uri() and theory_lines[loc.range.start.line].startswith("assume (5) sensor")
    hover = await client.text_document_hover_async(T.HoverParams(
        text_document=T.TextDocumentIdentifier(uri=uri), position=position("(5)")))
    assert "sensor assumption" in hover.contents.value and "bot_in_front |- exists D, R" in hover.contents.value
    # a theorem cited by a later one
    loc = await client.text_document_definition_async(T.DefinitionParams(
        text_document=T.TextDocumentIdentifier(uri=uri), position=position("from turn_sees_bottle", 6)))
    assert lines[loc.range.start.line].startswith("theorem turn_sees_bottle")

    symbols = await client.text_document_document_symbol_async(T.DocumentSymbolParams(
        text_document=T.TextDocumentIdentifier(uri=uri)))
    assert [s.name for s in symbols] == ["sees_bottle", "spinning", "turn_sees_bottle", "rule4_regresses"]


@pytest.mark.asyncio(loop_scope="module")
async def test_a_theory_lint_error_comes_and_goes(client: LanguageClient):
    text = THEORY.read_text(encoding="utf-8")
    uri = open_doc(client, THEORY, "tr")
    assert [d for d in await diagnostics_for(client, uri) if d.severity == T.DiagnosticSeverity.Error] == []
    broken = text.replace("assume (5) sensor:  bot_in_front", "assume (5) sensor:  bot_in_frnt")
    assert broken != text
    change(client, uri, 2, broken)
    diags = await diagnostics_for(client, uri, lambda ds: any(d.severity == T.DiagnosticSeverity.Error for d in ds))
    line = text[:text.index("assume (5) sensor")].count("\n")
    assert any(d.range.start.line == line and "bot_in_frnt" in d.message for d in diags)
    change(client, uri, 3, text)
    await diagnostics_for(client, uri, lambda ds: not any(d.severity == T.DiagnosticSeverity.Error for d in ds))
    symbols = await client.text_document_document_symbol_async(T.DocumentSymbolParams(
        text_document=T.TextDocumentIdentifier(uri=uri)))
    procedure = next(s for s in symbols if s.name == "get_close_to" and s.kind == T.SymbolKind.Function)
    assert [c.name for c in procedure.children][:2] == ["rule 1", "rule 2"]
