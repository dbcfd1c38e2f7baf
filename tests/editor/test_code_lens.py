"""Code lenses on a theory (tr_proofs/editor/server.py): a rule shows its
obligations' verdicts once `tr-prove obligations` has run on the theory with
the proof cache on, and none once the theory changed since."""

from __future__ import annotations

import asyncio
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
CACHE = Path(os.environ.get("TMPDIR", "/tmp")) / f"tr-proofs-lens-cache-{os.getpid()}"
THEORY_TEXT = (REPO / "tests" / "data" / "two_rules.tr").read_text(encoding="utf-8")

ENV = {k: v for k, v in os.environ.items() if k != "TR_PROOFS_NO_CACHE"}
ENV.update(PYTHONPATH=str(REPO), TR_PROOFS_CACHE_DIR=str(CACHE))


@pytest_lsp.fixture(config=ClientServerConfig(server_command=[sys.executable, "-m", "tr_proofs.cli", "lsp"], server_env=ENV))
async def client(lsp_client: LanguageClient):
    await lsp_client.initialize_session(T.InitializeParams(capabilities=T.ClientCapabilities(), root_uri=REPO.as_uri()))
    yield
    await lsp_client.shutdown_session()
    shutil.rmtree(CACHE, ignore_errors=True)


async def lenses_when_linted(client: LanguageClient, path: Path, version: int) -> list[T.CodeLens]:
    uri = path.as_uri()
    client.text_document_did_open(T.DidOpenTextDocumentParams(
        T.TextDocumentItem(uri=uri, language_id="tr", version=version, text=path.read_text(encoding="utf-8"))))

    async def wait():
        while True:
            params = await client.wait_for_notification(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
            if params.uri == uri:
                return
    await asyncio.wait_for(wait(), 300)
    return await client.text_document_code_lens_async(T.CodeLensParams(text_document=T.TextDocumentIdentifier(uri=uri)))


@pytest.mark.asyncio
async def test_a_rule_shows_its_cached_verdicts(client: LanguageClient, tmp_path):
    theory = tmp_path / "t.tr"
    theory.write_text(THEORY_TEXT, encoding="utf-8")
    assert list(await lenses_when_linted(client, theory, 1)) == []  # nothing computed yet
    subprocess.run([sys.executable, "-m", "tr_proofs.cli", "obligations", "--jobs", "1", str(theory)],
                   env=ENV, capture_output=True, timeout=300)
    lenses = await client.text_document_code_lens_async(T.CodeLensParams(text_document=T.TextDocumentIdentifier(uri=theory.as_uri())))
    by_line = {lens.range.start.line: lens.command.title for lens in lenses}
    assert set(by_line) == {5, 6}  # rule 1 and rule 2 of t()
    assert "ground_action: proved" in by_line[5] and "regression: refuted" in by_line[6]
    theory.write_text(THEORY_TEXT.replace("x > 5", "x > 6"), encoding="utf-8")
    lenses = await client.text_document_code_lens_async(T.CodeLensParams(text_document=T.TextDocumentIdentifier(uri=theory.as_uri())))
    assert list(lenses) == []
