"""Benchmark: the language server's answer to one edited step of the paper's proof.

Starts ``tr-prove lsp`` (a real process, driven over stdio by pygls'
client), opens proofs/turn_regression.trp and waits for its first
diagnostics (the cold check: every theorem through the kernel).  Then it
edits one step of the second theorem (``stops ... by (Action)``: a comment
appended to the line) and times how long the new diagnostics take; then the
same edit undone; last, a step of the first theorem (which the second
names, so both are re-proved).  The floor is a round trip that checks nothing (a hover
on a comment line).  The issue's target: an edited step answered in under 1 s.

    python bench/bench_lsp.py
"""

from __future__ import annotations

import asyncio
import os
import sys
import time
from pathlib import Path

from lsprotocol import types as T
from pygls.lsp.client import LanguageClient

REPO = Path(__file__).resolve().parent.parent
SCRIPT = REPO / "proofs" / "turn_regression.trp"
STEP = "  have stops: not active(get_close_to(bottle), 4) at j by (Action)"
FIRST = "  have spins: spinning at e'(i) by (1), (2)"  # a step of the first theorem, which the second names


async def main() -> None:
    client = LanguageClient("bench", "1")
    published: asyncio.Queue = asyncio.Queue()

    @client.feature(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    def on_diagnostics(params: T.PublishDiagnosticsParams):
        published.put_nowait((time.perf_counter(), params))

    @client.feature(T.PROGRESS)
    def on_progress(params):  # the server's work-done progress: not timed here
        pass

    env = dict(os.environ, PYTHONPATH=str(REPO))
    await client.start_io(sys.executable, "-m", "tr_proofs.cli", "lsp", "--no-cache", env=env)
    await client.initialize_async(T.InitializeParams(capabilities=T.ClientCapabilities(), root_uri=REPO.as_uri()))
    client.initialized(T.InitializedParams())
    uri = SCRIPT.as_uri()
    text = SCRIPT.read_text(encoding="utf-8")
    assert STEP in text
    start = time.perf_counter()
    client.text_document_did_open(T.DidOpenTextDocumentParams(T.TextDocumentItem(uri, "trp", 1, text)))
    at, first = await published.get()
    cold = at - start

    async def edit(version: int, new_text: str) -> tuple[float, int]:
        sent = time.perf_counter()
        client.text_document_did_change(T.DidChangeTextDocumentParams(
            T.VersionedTextDocumentIdentifier(uri=uri, version=version), [T.TextDocumentContentChangeWholeDocument(new_text)]))
        at, params = await published.get()
        return at - sent, len(params.diagnostics)

    edited, n_edited = await edit(2, text.replace(STEP, STEP + "  % edited"))
    broken, n_broken = await edit(3, text.replace(STEP, STEP.replace("by (Action)", "by (1)")))
    undone, n_undone = await edit(4, text)
    first_edited, n_first = await edit(5, text.replace(FIRST, FIRST + "  % edited"))
    sent = time.perf_counter()
    await client.text_document_hover_async(T.HoverParams(T.TextDocumentIdentifier(uri), T.Position(0, 0)))
    floor = time.perf_counter() - sent
    await client.shutdown_async(None)
    client.exit(None)
    await client.stop()
    print(f"tr-prove lsp, {SCRIPT.relative_to(REPO)} ({len(first.diagnostics)} diagnostics when opened):")
    print(f"  floor (a hover round trip)                 {floor:6.3f} s")
    print(f"  open: the cold check                       {cold:6.3f} s")
    print(f"  one step edited (comment), diagnostics     {edited:6.3f} s ({n_edited} diagnostics)")
    print(f"  one step broken (by (1)), diagnostics      {broken:6.3f} s ({n_broken} diagnostics)")
    print(f"  the edit undone, diagnostics               {undone:6.3f} s ({n_undone} diagnostics)")
    print(f"  a step of the first theorem edited         {first_edited:6.3f} s ({n_first} diagnostics; "
          "both theorems re-proved: the second names the first)")
    print(f"  edited / cold = {edited / cold:.3f}; target: an edited step under 1 s ({'met' if max(edited, broken, undone, first_edited) < 1 else 'not met'})")


if __name__ == "__main__":
    asyncio.run(main())
