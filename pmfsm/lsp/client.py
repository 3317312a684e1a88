"""A blocking LSP client for scripts, tests and benchmarks: pygls's `LanguageClient`
running on its own event loop thread, starting `pmfsm lsp` as a subprocess over stdio.

    with Client(cwd="gaits") as c:
        uri = c.open("trot.fsm")
        diags = c.diagnostics(uri)       # waits for the published diagnostics
        c.change(uri, new_text)          # a full-text didChange
        hover = c.request("text_document_hover", lsp.HoverParams(...))
"""
from __future__ import annotations

import asyncio
import os
import sys
import threading
import time
from pathlib import Path

from lsprotocol import types as lsp
from pygls.lsp.client import LanguageClient

SERVER = [sys.executable, "-m", "pmfsm", "lsp"]


class Client:
    def __init__(self, cwd: str | Path | None = None, init_options: dict | None = None,
                 command: list[str] | None = None, env: dict | None = None,
                 position_encodings: list[str] | None = None):
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True,
                                       name="lsp-client")
        self.thread.start()
        self.lsp = LanguageClient("pmfsm-client", "1")
        self.published: dict[str, list[tuple[float, lsp.PublishDiagnosticsParams]]] = {}
        self.logs: list[str] = []
        self.versions: dict[str, int] = {}
        self._changed = threading.Condition()

        @self.lsp.feature(lsp.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
        def on_diagnostics(params: lsp.PublishDiagnosticsParams) -> None:
            with self._changed:
                self.published.setdefault(params.uri, []).append((time.perf_counter(), params))
                self._changed.notify_all()

        @self.lsp.feature(lsp.WINDOW_LOG_MESSAGE)
        def on_log(params: lsp.LogMessageParams) -> None:
            with self._changed:
                self.logs.append(params.message)
                self._changed.notify_all()

        self.cwd = Path(cwd or os.getcwd()).resolve()
        command = command or SERVER
        self.stderr = bytearray()  # what the server wrote to stderr (drained: a full pipe
        self._await(self._start(command, env))  # would block the server)
        caps = lsp.ClientCapabilities(
            general=lsp.GeneralClientCapabilities(position_encodings=position_encodings)
            if position_encodings else None)
        self.init = self._await(self.lsp.initialize_async(lsp.InitializeParams(
            capabilities=caps, root_uri=self.cwd.as_uri(), initialization_options=init_options)))
        self.notify("initialized", lsp.InitializedParams())

    # ---- plumbing ----------------------------------------------------------------------
    async def _start(self, command: list[str], env: dict | None) -> None:
        await self.lsp.start_io(*command, cwd=str(self.cwd), env=env)
        self.process = self.lsp._server

        async def drain() -> None:
            while chunk := await self.process.stderr.read(65536):
                self.stderr += chunk

        self._drain = asyncio.ensure_future(drain())

    def _await(self, coro, timeout: float = 60.0):
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(timeout)

    def notify(self, method: str, params) -> None:
        """Send a notification by pygls's method name (`text_document_did_open`,
        `initialized`, `exit`) from the loop's thread."""
        fn = getattr(self.lsp, method)
        done = threading.Event()

        def send():
            fn(params)
            done.set()

        self.loop.call_soon_threadsafe(send)
        done.wait(10)

    def request(self, method: str, params, timeout: float = 60.0):
        """A request by pygls's method name without `_async`: `text_document_hover`."""
        return self._await(getattr(self.lsp, f"{method}_async")(params), timeout)

    # ---- documents ---------------------------------------------------------------------
    def uri(self, path: str | Path) -> str:
        return (self.cwd / path).resolve().as_uri()

    def open(self, path: str | Path, text: str | None = None, language: str = "pmfsm") -> str:
        uri = self.uri(path)
        text = (self.cwd / path).read_text() if text is None else text
        self.versions[uri] = 1
        self.notify("text_document_did_open", lsp.DidOpenTextDocumentParams(
            lsp.TextDocumentItem(uri=uri, language_id=language, version=1, text=text)))
        return uri

    def change(self, uri: str, text: str) -> int:
        """Replace the whole text; returns the new version."""
        self.versions[uri] += 1
        self.notify("text_document_did_change", lsp.DidChangeTextDocumentParams(
            lsp.VersionedTextDocumentIdentifier(uri=uri, version=self.versions[uri]),
            [lsp.TextDocumentContentChangeWholeDocument(text=text)]))
        return self.versions[uri]

    def edit(self, uri: str, start: tuple[int, int], end: tuple[int, int], text: str) -> int:
        """An incremental didChange: replace the range (line, character) .. (line,
        character) by `text`, as editors send keystrokes; returns the new version."""
        self.versions[uri] += 1
        where = lsp.Range(lsp.Position(*start), lsp.Position(*end))
        self.notify("text_document_did_change", lsp.DidChangeTextDocumentParams(
            lsp.VersionedTextDocumentIdentifier(uri=uri, version=self.versions[uri]),
            [lsp.TextDocumentContentChangePartial(range=where, text=text)]))
        return self.versions[uri]

    def close_document(self, uri: str) -> None:
        self.notify("text_document_did_close", lsp.DidCloseTextDocumentParams(lsp.TextDocumentIdentifier(uri)))

    def diagnostics(self, uri: str, version: int | None = None, after: int = 0,
                    timeout: float = 60.0) -> list[lsp.Diagnostic]:
        """The diagnostics published for `uri` (for `version`, default the latest sent),
        waiting for them; `after`: skip the first `after` publications."""
        return self.wait_publish(uri, version, after, timeout)[1].diagnostics

    def wait_publish(self, uri: str, version: int | None = None, after: int = 0,
                     timeout: float = 60.0) -> tuple[float, lsp.PublishDiagnosticsParams]:
        want = self.versions.get(uri) if version is None else version
        deadline = time.monotonic() + timeout
        with self._changed:
            while True:
                for stamp, p in self.published.get(uri, [])[after:]:
                    if p.version == want:
                        return stamp, p
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no diagnostics for {uri} version {want}; the "
                                       f"server's stderr ends: {bytes(self.stderr[-2000:])!r}")
                self._changed.wait(left)

    def diagnostics_until(self, uri: str, wanted, timeout: float = 60.0) -> list[lsp.Diagnostic]:
        """Wait until the latest diagnostics published for `uri` satisfy `wanted`
        (a re-check that follows an edit of another document: a reflex the gait includes)."""
        deadline = time.monotonic() + timeout
        with self._changed:
            while True:
                latest = self.published.get(uri, [])
                if latest and wanted(latest[-1][1].diagnostics):
                    return latest[-1][1].diagnostics
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"{uri}: the latest diagnostics never satisfied the test: "
                                       f"{latest[-1][1].diagnostics if latest else None}")
                self._changed.wait(left)

    def close(self) -> None:
        try:
            self._await(self.lsp.shutdown_async(None), 10)
            self.notify("exit", None)
        except Exception:
            pass
        try:
            self._await(self.lsp.stop(), 10)
        except Exception:
            pass
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(5)

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
