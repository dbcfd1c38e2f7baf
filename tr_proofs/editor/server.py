"""The language server, ``tr-prove lsp`` (stdio), on pygls and lsprotocol.

For ``.tr`` and ``.qlg`` files it publishes lint's errors and warnings; for
``.trp`` scripts the check's failing steps (the same message and position as
``tr-prove check``), ``sorry`` steps as warnings, and an inconsistent theory.
Checks run on one worker thread, off the protocol's loop, a short while
after the last change; a change while a check runs cancels it before its
next theorem, and only the newest version's diagnostics are published.
Theorems come from the proof cache (:mod:`tr_proofs.cache`) when their
inputs are unchanged, so an edit re-proves the edited theorem only (and the
theorems that name it).  Each check reports work-done progress.

Hover: on a declared name (a percept or action, a procedure, an assumption's
label, an environment variable, a define, a theorem) its declaration; on any
other place of a proof line, the goal and hypotheses there (:func:`goals_at`).
Go to definition: the same names, across the theory's and the script's
imports.  Document symbols: procedures and their rules, declarations,
assumptions, defines and theorems.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Optional
from urllib.parse import unquote, urlparse

from lsprotocol import types as T
from pygls.lsp.server import LanguageServer

from .. import __version__
from ..cache import ProofCache, obligation_verdicts
from ..cache.checking import Cancelled, check_script_cached
from ..diagnostics import Diagnostic, InputError, Source, Span, UnsupportedError
from ..lang import ast as A
from ..logic.theory import DiagnosticSink, load_modules, theory_from_modules
from ..proof.goals import goals_at
from ..proof.script import Definition, TheoremSpec, parse_script_file, parse_script_text
from ..solver import SolverSettings
from ..syntax.parser import parse_program, parse_theory_text

#: seconds after a change before its check starts (a burst of keystrokes is one check)
SETTLE = 0.05

_NAME = re.compile(r"\([A-Za-z0-9_]+\)|[A-Za-z_][A-Za-z0-9_]*")


@dataclass
class Decl:
    name: str
    kind: str
    span: Span
    detail: str
    children: list["Decl"] = field(default_factory=list)


@dataclass
class DocState:
    generation: int = 0
    result: Optional[object] = None  # the newest CheckResult of a script
    decls: dict[str, Decl] = field(default_factory=dict)
    symbols: list[Decl] = field(default_factory=list)


def path_of(uri: str) -> str:
    return unquote(urlparse(uri).path)


def uri_of(path: str) -> str:
    from pathlib import Path

    return Path(os.path.abspath(path)).as_uri()


def lsp_range(span: Span) -> T.Range:
    return T.Range(T.Position(span.line - 1, span.column - 1), T.Position(span.end_line - 1, max(span.end_column - 1, 0)))


def span_text(span: Span) -> str:
    lines = span.source.text.split("\n")[span.line - 1:span.end_line]
    if not lines:
        return ""
    if len(lines) == 1:
        return lines[0][span.column - 1:span.end_column - 1]
    lines[0] = lines[0][span.column - 1:]
    lines[-1] = lines[-1][:span.end_column - 1]
    return "\n".join(lines)


def lsp_diagnostic(d: Diagnostic, fallback: Optional[Span], path: str) -> T.Diagnostic:
    """A diagnostic as the protocol has it: the command line's message (and
    hint) at its span; one in another file is shown at ``fallback`` (the
    theory line) with that file's location in front."""
    message = d.message + (f"\nhint: {d.hint}" if d.hint else "")
    span = d.span
    if span is None or os.path.realpath(span.path) != os.path.realpath(path):
        if span is not None:
            message = f"{span.path}:{span.line}:{span.column}: {message}"
        span = fallback
    rng = lsp_range(span) if span is not None else T.Range(T.Position(0, 0), T.Position(0, 1))
    severity = {"error": T.DiagnosticSeverity.Error, "warning": T.DiagnosticSeverity.Warning}.get(
        d.severity, T.DiagnosticSeverity.Information)
    return T.Diagnostic(range=rng, message=message, severity=severity, source="tr-prove")


# ------------------------------------------------------------ declarations


def module_decls(modules: list[A.Module]) -> list[Decl]:
    out: list[Decl] = []
    for m in modules:
        for item in m.items:
            if item.span is None:
                continue
            if isinstance(item, A.Procedure):
                rules = [Decl(f"rule {i}", "rule", r.span, span_text(r.span)) for i, r in enumerate(item.rules, 1) if r.span]
                out.append(Decl(item.name, "procedure", item.span, span_text(item.span).split("\n")[0].rstrip(" {"), rules))
            elif isinstance(item, A.Declaration):
                for sig in item.signatures:
                    if sig.span is not None:
                        out.append(Decl(sig.name, item.kind, sig.span, f"{item.kind} {span_text(sig.span)}"))
            elif isinstance(item, A.Assume):
                out.append(Decl(f"({item.label})", f"{item.kind} assumption", item.span, span_text(item.span)))
            elif isinstance(item, A.EnvDecl):
                for var in item.vars:
                    if var.span is not None:
                        out.append(Decl(var.name, "environment variable", var.span, f"env {span_text(var.span)}"))
            elif isinstance(item, A.TypeDef):
                out.append(Decl(item.name, "type", item.span, span_text(item.span)))
    return out


def script_decls(script) -> list[Decl]:
    out: list[Decl] = []
    for item in script.items:
        if item.span is None:
            continue
        if isinstance(item, Definition):
            out.append(Decl(item.name, "define", item.span, span_text(item.span)))
        elif isinstance(item, TheoremSpec):
            head = item.span.source.line(item.span.line).strip()
            out.append(Decl(item.name, item.kind, item.span, head))
    return out


def imported_script_decls(script) -> list[Decl]:
    out: list[Decl] = []
    for imp in script.imports:
        try:
            other = parse_script_file(script.import_file(imp))
        except (InputError, OSError):
            continue
        out += [d for d in script_decls(other) if d.kind in ("theorem", "lemma")]
    return out


def index(decls: list[Decl]) -> dict[str, Decl]:
    by_name: dict[str, Decl] = {}
    for d in decls:
        by_name.setdefault(d.name, d)
    return by_name


# ------------------------------------------------------------ checks


def lint_text(path: str, text: str):
    """What ``tr-prove lint`` says of ``text`` as the file at ``path`` (its
    imports read from disk)."""
    try:
        parse = parse_theory_text if path.endswith(".tr") else parse_program
        main = parse(text, path)
        modules: list[A.Module] = []
        base = os.path.dirname(path)
        for item in main.items:
            if isinstance(item, A.Import):
                for m in load_modules(os.path.join(base, item.path)):
                    if all(os.path.realpath(m.path) != os.path.realpath(x.path) for x in modules):
                        modules.append(m)
        modules.append(main)
    except InputError as exc:
        return list(exc.diagnostics), []
    sink = DiagnosticSink()
    theory_from_modules(path, modules, sink=sink)
    return list(sink.items), modules


class TrServer(LanguageServer):
    def __init__(self, cache_dir: Optional[str] = None):
        super().__init__("tr-prove", __version__)
        self.docs: dict[str, DocState] = {}
        self.lock = threading.Lock()
        self.worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="tr-prove-check")
        self.private_cache = None
        if cache_dir is None:
            self.private_cache = tempfile.mkdtemp(prefix="tr-prove-lsp-")
            cache_dir = self.private_cache
        self.cache = ProofCache(cache_dir)
        self.settings = SolverSettings()
        self.progress_tokens: set[str] = set()
        self.session: dict = {}  # per script: kernel theory and theorems (tr_proofs.cache.checking)

    def state(self, uri: str) -> DocState:
        with self.lock:
            return self.docs.setdefault(uri, DocState())

    def schedule(self, uri: str) -> None:
        import asyncio

        self.loop = asyncio.get_running_loop()  # the protocol's loop: replies are sent from it
        st = self.state(uri)
        with self.lock:
            st.generation += 1
            generation = st.generation
        self.worker.submit(self._check_logged, uri, generation)

    def _check_logged(self, uri: str, generation: int) -> None:
        try:
            self._check(uri, generation)
        except Exception:  # the worker's errors would vanish in its future otherwise
            import traceback

            traceback.print_exc()

    def _current(self, uri: str, generation: int) -> bool:
        with self.lock:
            return self.docs.get(uri, DocState()).generation == generation

    def _publish(self, uri: str, generation: int, diagnostics: list[T.Diagnostic]) -> None:
        def send():
            if self._current(uri, generation):
                self.text_document_publish_diagnostics(T.PublishDiagnosticsParams(uri=uri, diagnostics=diagnostics))
        self.loop.call_soon_threadsafe(send)

    def _check(self, uri: str, generation: int) -> None:
        import time

        time.sleep(SETTLE)
        if not self._current(uri, generation):
            return
        try:
            doc = self.workspace.get_text_document(uri)
            text = doc.source
        except Exception:
            return
        path = path_of(uri)
        token = f"tr-prove-check-{generation}-{os.path.basename(path)}"
        self.loop.call_soon_threadsafe(self._progress_begin, token, os.path.basename(path))
        try:
            if path.endswith(".trp"):
                diagnostics = self._check_script(uri, path, text, generation)
            else:
                diagnostics = self._lint(uri, path, text)
        except Cancelled:
            return
        except Exception as exc:  # a bug in tr-proofs: say so in the editor, never crash the server
            diagnostics = [T.Diagnostic(range=T.Range(T.Position(0, 0), T.Position(0, 1)), source="tr-prove",
                                        message=f"internal error: {type(exc).__name__}: {exc}",
                                        severity=T.DiagnosticSeverity.Error)]
        finally:
            self.loop.call_soon_threadsafe(self._progress_end, token)
        self._publish(uri, generation, diagnostics)

    def _progress_begin(self, token: str, name: str) -> None:
        caps = self.client_capabilities.window
        if caps is None or not caps.work_done_progress:
            return
        self.progress_tokens.add(token)
        self.work_done_progress.create(token)
        self.work_done_progress.begin(token, T.WorkDoneProgressBegin(title=f"tr-prove: checking {name}", cancellable=False))

    def _progress_end(self, token: str) -> None:
        if token not in self.progress_tokens:
            return
        self.progress_tokens.discard(token)
        try:
            self.work_done_progress.end(token, T.WorkDoneProgressEnd(message="done"))
        except Exception:  # the token was never created (no client support)
            pass

    def _lint(self, uri: str, path: str, text: str) -> list[T.Diagnostic]:
        diags, modules = lint_text(path, text)
        st = self.state(uri)
        if modules:
            decls = module_decls(modules)
            st.decls = index(decls)
            st.symbols = [d for d in decls if os.path.realpath(d.span.path) == os.path.realpath(path)]
        return [lsp_diagnostic(d, None, path) for d in diags if d.span is None
                or os.path.realpath(d.span.path) == os.path.realpath(path)]

    def _check_script(self, uri: str, path: str, text: str, generation: int) -> list[T.Diagnostic]:
        st = self.state(uri)
        try:
            result, _files = check_script_cached(path, self.settings, self.cache, text=text,
                                                 cancelled=lambda: not self._current(uri, generation),
                                                 session=self.session.setdefault(uri, {}))
        except (InputError, UnsupportedError) as exc:
            diags = exc.diagnostics if isinstance(exc, InputError) else [exc.diagnostic()]
            return [lsp_diagnostic(d, None, path) for d in diags]
        script = result.script
        decls = script_decls(script)
        modules = result.modules
        st.decls = index(decls + imported_script_decls(script) + module_decls(modules))
        st.symbols = decls
        st.result = result
        fallback = script.theory_span
        out = [lsp_diagnostic(d, fallback, path) for d in result.errors + result.warnings]
        for t in result.theorems:
            for s in t.steps:
                if s.status == "sorry":
                    span = Span.point(script.source, s.line, s.column)
                    out.append(lsp_diagnostic(Diagnostic("warning", f"sorry: the goal is admitted in {t.name}, not proved", span),
                                              fallback, path))
        if result.vacuous:
            v = result.vacuity
            message = (f"the theory's assumptions admit no trace ({v.method}; "
                       f"{', '.join(v.labels) or 'its own constraints'}): every theorem about it holds vacuously")
            out.append(lsp_diagnostic(Diagnostic("error", message, fallback), fallback, path))
        if not result.theorems:
            out.append(lsp_diagnostic(Diagnostic("error", "the script states no theorem, so it proves nothing", fallback), fallback, path))
        return out

    def shutdown_work(self) -> None:
        self.worker.shutdown(wait=False, cancel_futures=True)
        if self.private_cache:
            shutil.rmtree(self.private_cache, ignore_errors=True)


def word_at(text: str, line: int, character: int) -> Optional[str]:
    lines = text.split("\n")
    if not 0 <= line < len(lines):
        return None
    for m in _NAME.finditer(lines[line]):
        if m.start() <= character < m.end() or (m.end() == character and m.start() < character):
            return m.group()
    return None


def build_server(cache_dir: Optional[str] = None) -> TrServer:
    server = TrServer(cache_dir)

    @server.feature(T.TEXT_DOCUMENT_DID_OPEN)
    def did_open(ls: TrServer, params: T.DidOpenTextDocumentParams):
        ls.schedule(params.text_document.uri)

    @server.feature(T.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls: TrServer, params: T.DidChangeTextDocumentParams):
        ls.schedule(params.text_document.uri)

    @server.feature(T.TEXT_DOCUMENT_DID_SAVE)
    def did_save(ls: TrServer, params: T.DidSaveTextDocumentParams):
        ls.schedule(params.text_document.uri)

    @server.feature(T.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls: TrServer, params: T.DidCloseTextDocumentParams):
        with ls.lock:
            ls.docs.pop(params.text_document.uri, None)
        ls.text_document_publish_diagnostics(T.PublishDiagnosticsParams(uri=params.text_document.uri, diagnostics=[]))

    def declaration(ls: TrServer, uri: str, pos: T.Position) -> Optional[Decl]:
        word = word_at(ls.workspace.get_text_document(uri).source, pos.line, pos.character)
        if word is None:
            return None
        return ls.state(uri).decls.get(word)

    @server.feature(T.TEXT_DOCUMENT_HOVER)
    def hover(ls: TrServer, params: T.HoverParams) -> Optional[T.Hover]:
        uri = params.text_document.uri
        d = declaration(ls, uri, params.position)
        if d is not None:
            where = f"{os.path.basename(d.span.path)}:{d.span.line}"
            return T.Hover(contents=T.MarkupContent(kind=T.MarkupKind.Markdown,
                                                    value=f"**{d.kind}** ({where})\n\n```\n{d.detail}\n```"))
        st = ls.state(uri)
        if st.result is None or not uri.endswith(".trp"):
            return None
        try:
            g = goals_at(path_of(uri), params.position.line + 1, result=st.result)
        except InputError:
            return None
        if g.theorem is None:
            return None
        return T.Hover(contents=T.MarkupContent(kind=T.MarkupKind.Markdown, value=f"```\n{g.render()}\n```"))

    @server.feature(T.TEXT_DOCUMENT_DEFINITION)
    def definition(ls: TrServer, params: T.DefinitionParams) -> Optional[T.Location]:
        d = declaration(ls, params.text_document.uri, params.position)
        if d is None:
            return None
        return T.Location(uri=uri_of(d.span.path), range=lsp_range(d.span))

    @server.feature(T.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    def symbols(ls: TrServer, params: T.DocumentSymbolParams) -> list[T.DocumentSymbol]:
        kinds = {"procedure": T.SymbolKind.Function, "rule": T.SymbolKind.Method, "define": T.SymbolKind.Constant,
                 "theorem": T.SymbolKind.Class, "lemma": T.SymbolKind.Class, "type": T.SymbolKind.Enum,
                 "environment variable": T.SymbolKind.Variable}

        def sym(d: Decl) -> T.DocumentSymbol:
            kind = kinds.get(d.kind, T.SymbolKind.Property if d.kind.endswith("assumption") else T.SymbolKind.Event)
            return T.DocumentSymbol(name=d.name, kind=kind, range=lsp_range(d.span), selection_range=lsp_range(d.span),
                                    detail=d.kind, children=[sym(c) for c in d.children])
        return [sym(d) for d in ls.state(params.text_document.uri).symbols]

    @server.feature(T.TEXT_DOCUMENT_CODE_LENS)
    def code_lens(ls: TrServer, params: T.CodeLensParams) -> list[T.CodeLens]:
        """On a theory, per rule, the verdicts of its obligations, when a
        ``tr-prove obligations`` run of this theory (default task, bound and
        settings) is in the proof cache with every file it read unchanged."""
        uri = params.text_document.uri
        path = path_of(uri)
        if path.endswith(".trp"):
            return []
        verdicts = obligation_verdicts(ls.cache, path)
        if not verdicts:
            return []
        lenses = []
        for proc in ls.state(uri).symbols:
            if proc.kind != "procedure":
                continue
            for number, rule in enumerate(proc.children, 1):
                mine = [v for v in verdicts if isinstance(v, dict) and v.get("rule") == number
                        and str(v.get("call") or "").split("(")[0] == proc.name]
                if mine:
                    title = "; ".join(f"{v['kind']}: {v['status']}" for v in mine)
                    lenses.append(T.CodeLens(range=lsp_range(rule.span), command=T.Command(title=title, command="")))
        return lenses

    @server.feature(T.SHUTDOWN)
    def shutdown(ls: TrServer, params=None):
        ls.shutdown_work()

    return server


def serve(cache_dir: Optional[str] = None) -> None:
    build_server(cache_dir).start_io()
