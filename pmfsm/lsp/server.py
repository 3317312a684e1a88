"""The language server: pygls handlers over the analysis of each open document.

Checks run on one worker thread, off the event loop, so the loop keeps reading the
editor's changes while a check runs. Per document at most one check is in flight; the
changes that arrive meanwhile coalesce into one re-check of the latest text, and a result
for a text that has since changed is never published (`debounceMs` in the initialization
options makes each check wait, gathering the edits made meanwhile; the default, 0, adds no
latency). A change to a reflex re-checks the open gaits that include it. An experiment
file (YAML with top-level `arms:` and `tests:` or `claims:`, `analysis.is_experiment`) gets
the diagnostics of `pmfsm experiment` (`pmfsm.experiment.spec.parse`) for its text as the
editor holds it. Every failure stays inside the server: a document that breaks the checker gets one diagnostic saying so, a request
that fails answers nothing, and the server goes on serving.
"""
from __future__ import annotations

import asyncio
import functools
import logging
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import unquote, urlparse

from lsprotocol import types as lsp
from pygls.lsp.server import LanguageServer

from pmfsm import __version__
from pmfsm.dsl import modelcheck
from pmfsm.lsp import actions, complete, formatting, hover, navigate
from pmfsm.lsp.analysis import Analysis, analyze, analyze_experiment, is_experiment, is_spec
from pmfsm.lsp.convert import SOURCE, Converter
from pmfsm.lsp.words import cursor_at

log = logging.getLogger("pmfsm.lsp")
COMPLETION_TRIGGERS = [" ", ":", "=", ",", "("]


def path_of(uri: str) -> Path:
    """A document's file; an unsaved one (`untitled:x.fsm`) is named in the working folder."""
    parsed = urlparse(uri)
    if parsed.scheme == "file":
        return Path(unquote(parsed.path))
    return Path.cwd() / Path(unquote(parsed.path)).name


class PmfsmServer(LanguageServer):
    def __init__(self):
        super().__init__("pmfsm", __version__,
                         text_document_sync_kind=lsp.TextDocumentSyncKind.Incremental)
        self.analyses: dict[str, Analysis] = {}  # uri -> the latest published analysis
        self.last_parsed: dict[str, Analysis] = {}  # uri -> the latest one with an IR
        self.dirty: set[str] = set()  # uris changed since their check started
        self.running: dict[str, asyncio.Task] = {}
        self.pool = ThreadPoolExecutor(1, thread_name_prefix="pmfsm-check")
        self.control_hz = modelcheck.DEFAULT_CONTROL_HZ
        self.max_configs = modelcheck.MAX_CONFIGS
        self.debounce_s = 0.0

    # ---- documents ---------------------------------------------------------------------
    @property
    def encoding(self) -> str:
        enc = self.workspace.position_encoding or "utf-16"
        return str(getattr(enc, "value", enc))

    def ours(self, uri: str) -> bool:
        doc = self.workspace.text_documents.get(uri)
        return doc is not None and is_spec(path_of(uri), doc.source)

    def experiment(self, uri: str) -> bool:
        """An experiment file (diagnostics only: the other features are the specs')."""
        doc = self.workspace.text_documents.get(uri)
        return doc is not None and is_experiment(path_of(uri), doc.source)

    def unsaved(self) -> dict[Path, str]:
        """The open documents' texts by resolved path (read in place of their files)."""
        return {path_of(uri).resolve(): doc.source
                for uri, doc in self.workspace.text_documents.items()}

    def analysis_job(self, uri: str):
        """A check of the document's current text, for the worker thread: everything it
        reads is taken here, on the loop's thread (the loop changes the documents)."""
        doc = self.workspace.text_documents[uri]
        if self.experiment(uri):
            return functools.partial(analyze_experiment, path_of(uri), doc.source, doc.version)
        texts = self.unsaved()
        return functools.partial(analyze, path_of(uri), doc.source, doc.version,
                                 lambda p: texts.get(p.resolve()), self.control_hz,
                                 self.max_configs)

    async def fresh(self, uri: str) -> Analysis | None:
        """The analysis of the document's current version (checked now if stale)."""
        doc = self.workspace.text_documents.get(uri)
        if doc is None or not self.ours(uri):
            return None
        known = self.analyses.get(uri)
        if known is None or known.version != doc.version or known.text != doc.source:
            known = await asyncio.get_running_loop().run_in_executor(
                self.pool, self.analysis_job(uri))
            self._remember(uri, known)
        return known

    def _remember(self, uri: str, analysis: Analysis) -> None:
        if analysis.spec is not None:
            self.last_parsed[uri] = analysis

    def names(self, uri: str, current: Analysis) -> Analysis:
        """The analysis to take names from (legs, constants, groups): the current one, or
        while the text does not parse (mid-edit), the latest one that did."""
        if current.spec is not None:
            return current
        return self.last_parsed.get(uri, current)

    def others(self, uri: str) -> list[Analysis]:
        return [a for u, a in self.analyses.items() if u != uri]

    # ---- diagnostics -------------------------------------------------------------------
    def request_check(self, uri: str) -> None:
        self.dirty.add(uri)
        if uri not in self.running:
            self.running[uri] = asyncio.ensure_future(self._check_loop(uri))

    async def _check_loop(self, uri: str) -> None:
        loop = asyncio.get_running_loop()
        try:
            while uri in self.dirty:
                await asyncio.sleep(self.debounce_s)  # 0: lets queued changes in first
                self.dirty.discard(uri)
                if uri not in self.workspace.text_documents:
                    return
                experiment = self.experiment(uri)
                if not experiment and not self.ours(uri):  # other YAML (a task, a config)
                    self.publish(uri, [], self.workspace.text_documents[uri].version)
                    return
                version = self.workspace.text_documents[uri].version
                try:
                    analysis = await loop.run_in_executor(self.pool, self.analysis_job(uri))
                    if uri in self.dirty:
                        continue  # the text changed during the check: check the latest
                    found = Converter(analysis, self.encoding, self.unsaved()).all()
                except Exception as err:  # a bug in the checker: said, never a crash
                    log.exception("checking %s failed", uri)
                    self.publish(uri, [internal_error(err)], version)
                    continue
                if experiment:  # no spec: never a name source for the spec features
                    self.analyses.pop(uri, None)
                else:
                    self.analyses[uri] = analysis
                    self._remember(uri, analysis)
                self.publish(uri, found, analysis.version)
                self.window_log_message(lsp.LogMessageParams(
                    lsp.MessageType.Log, f"checked {analysis.file} (version {analysis.version}): "
                    f"{analysis.check_ms:.1f} ms check, {analysis.prove_ms:.1f} ms model checker"))
                self._recheck_includers(analysis)
        finally:
            self.running.pop(uri, None)

    def _recheck_includers(self, changed: Analysis) -> None:
        me = changed.path.resolve()
        for uri, a in list(self.analyses.items()):
            if a is not changed and me in {p.resolve() for p in a.reflex_paths}:
                self.request_check(uri)

    def publish(self, uri: str, diagnostics: list[lsp.Diagnostic], version: int | None) -> None:
        self.text_document_publish_diagnostics(
            lsp.PublishDiagnosticsParams(uri=uri, diagnostics=diagnostics, version=version))


def internal_error(err: Exception) -> lsp.Diagnostic:
    text = " ".join(str(err).split())[:200]
    return lsp.Diagnostic(
        range=lsp.Range(lsp.Position(0, 0), lsp.Position(0, 1)),
        message=f"internal error: {type(err).__name__}: {text}\nhint: this is a bug in "
        "pmfsm, not in the spec; `pmfsm compile --check` with PMFSM_DEBUG=1 shows the "
        "traceback; please report it",
        severity=lsp.DiagnosticSeverity.Error, code="internal", source=SOURCE)


def contained(handler):
    """A request handler whose failure answers None (logged), never a dead server."""
    @functools.wraps(handler)
    async def wrapped(ls: PmfsmServer, params):
        try:
            return await handler(ls, params)
        except Exception:
            log.exception("%s failed", handler.__name__)
            return None
    return wrapped


def create_server() -> PmfsmServer:
    server = PmfsmServer()

    @server.feature(lsp.INITIALIZE)
    def initialize(ls: PmfsmServer, params: lsp.InitializeParams) -> None:
        _configure(ls, params.initialization_options)

    @server.feature(lsp.TEXT_DOCUMENT_DID_OPEN)
    def did_open(ls: PmfsmServer, params: lsp.DidOpenTextDocumentParams) -> None:
        ls.request_check(params.text_document.uri)

    @server.feature(lsp.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls: PmfsmServer, params: lsp.DidChangeTextDocumentParams) -> None:
        ls.request_check(params.text_document.uri)

    @server.feature(lsp.TEXT_DOCUMENT_DID_SAVE)
    def did_save(ls: PmfsmServer, params: lsp.DidSaveTextDocumentParams) -> None:
        ls.request_check(params.text_document.uri)

    @server.feature(lsp.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls: PmfsmServer, params: lsp.DidCloseTextDocumentParams) -> None:
        uri = params.text_document.uri
        closed = ls.analyses.pop(uri, None)
        ls.last_parsed.pop(uri, None)
        ls.dirty.discard(uri)
        ls.publish(uri, [], None)
        if closed is not None:  # gaits that read its unsaved text now read the file
            ls._recheck_includers(closed)

    @server.feature(lsp.TEXT_DOCUMENT_HOVER)
    @contained
    async def on_hover(ls: PmfsmServer, params: lsp.HoverParams):
        found = await _at(ls, params)
        text = found and hover.hover_text(found[0], found[1], ls.control_hz, found[2])
        return lsp.Hover(lsp.MarkupContent(lsp.MarkupKind.Markdown, text)) if text else None

    @server.feature(lsp.TEXT_DOCUMENT_COMPLETION,
                    lsp.CompletionOptions(trigger_characters=COMPLETION_TRIGGERS))
    @contained
    async def on_completion(ls: PmfsmServer, params: lsp.CompletionParams):
        found = await _at(ls, params)
        if found is None:
            return None
        a, c, others = found
        items = complete.completions(ls.names(params.text_document.uri, a), c, others)
        return lsp.CompletionList(is_incomplete=False, items=items)

    @server.feature(lsp.TEXT_DOCUMENT_DEFINITION)
    @contained
    async def on_definition(ls: PmfsmServer, params: lsp.DefinitionParams):
        found = await _at(ls, params)
        return found and navigate.Navigator(found[0], found[2], ls.encoding).definition(
            found[1]) or None

    @server.feature(lsp.TEXT_DOCUMENT_REFERENCES)
    @contained
    async def on_references(ls: PmfsmServer, params: lsp.ReferenceParams):
        found = await _at(ls, params)
        return found and navigate.Navigator(found[0], found[2], ls.encoding).references(
            found[1], params.context.include_declaration) or None

    @server.feature(lsp.TEXT_DOCUMENT_FORMATTING)
    @contained
    async def on_formatting(ls: PmfsmServer, params: lsp.DocumentFormattingParams):
        return _format(ls, params.text_document.uri, None)

    @server.feature(lsp.TEXT_DOCUMENT_RANGE_FORMATTING)
    @contained
    async def on_range_formatting(ls: PmfsmServer, params: lsp.DocumentRangeFormattingParams):
        return _format(ls, params.text_document.uri, params.range)

    @server.feature(lsp.TEXT_DOCUMENT_CODE_ACTION, lsp.CodeActionOptions(
        code_action_kinds=[lsp.CodeActionKind.QuickFix]))
    @contained
    async def on_code_action(ls: PmfsmServer, params: lsp.CodeActionParams):
        uri = params.text_document.uri
        doc = ls.workspace.text_documents.get(uri)
        if doc is None or not ls.ours(uri):
            return None
        path = path_of(uri)
        return actions.code_actions(uri, doc.source, path.suffix, path.stem, ls.encoding,
                                    [d for d in params.context.diagnostics
                                     if d.source == SOURCE]) or None

    return server


def _configure(ls: PmfsmServer, options) -> None:
    """initializationOptions: controlHz (the checker's control rate, Hz), maxConfigs
    (its search bound), debounceMs (a wait before each check, gathering the edits made
    meanwhile)."""
    if not isinstance(options, dict):
        return
    hz, limit, wait = options.get("controlHz"), options.get("maxConfigs"), options.get("debounceMs")
    if isinstance(hz, (int, float)) and 0 < hz <= 10_000:
        ls.control_hz = float(hz)
    if isinstance(limit, int) and 0 < limit <= 10 * modelcheck.MAX_CONFIGS:
        ls.max_configs = limit
    if isinstance(wait, (int, float)) and 0 <= wait <= 5_000:
        ls.debounce_s = wait / 1000.0


async def _at(ls: PmfsmServer, params):
    """(analysis, cursor, the other documents' analyses) of a positional request, or
    None for a document that is not a spec."""
    from pmfsm.lsp.positions import Codec

    uri = params.text_document.uri
    a = await ls.fresh(uri)
    if a is None:
        return None
    line0, char = Codec(a.text, ls.encoding).to_chars(params.position)
    return a, cursor_at(a.text, line0, char, a.path.suffix), ls.others(uri)


def _format(ls: PmfsmServer, uri: str, within: lsp.Range | None):
    doc = ls.workspace.text_documents.get(uri)
    path = path_of(uri)
    if doc is None or path.suffix != ".fsm":
        return None  # fmt formats .fsm files only
    from pmfsm.dsl.limits import too_large

    if too_large(len(doc.source.encode("utf-8", "surrogatepass")), "the file"):
        return None  # the limits of compile hold: its diagnostic says so
    return formatting.format_edits(doc.source, path.name, ls.encoding, within) or None


def serve() -> None:
    """Serve over stdin/stdout until the client says exit."""
    logging.basicConfig(level=logging.WARNING, format="pmfsm lsp: %(levelname)s %(message)s")
    create_server().start_io()
