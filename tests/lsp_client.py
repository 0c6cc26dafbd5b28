"""A small JSON-RPC client that drives `tactic lsp` over stdio as an editor would (tests and the screenshot)."""

from __future__ import annotations

import itertools
import json
import os
import queue
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
HANG = 60.0  # seconds: only a guard against a hung server, never a speed limit


class LspClient:
    def __init__(self, cwd: Path, extra_args: list[str] | None = None, debounce: float | None = 0.01,
                 root: Path | None = None):
        """``debounce``: the server's (None: its default); ``root``: the source tree to run (default this one)."""
        env = dict(os.environ, PYTHONPATH=str(root or ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        wait = ["--debounce", str(debounce)] if debounce is not None else []
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "tactic_dsl", *(extra_args or []), "lsp", *wait],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=cwd, env=env)
        self.ids = itertools.count(1)
        self.responses: dict[int, queue.Queue[dict[str, Any]]] = {}
        self.notifications: queue.Queue[dict[str, Any]] = queue.Queue()
        self.diagnostics: dict[str, list[dict[str, Any]]] = {}
        self.lock = threading.Lock()
        self.stderr: list[bytes] = []
        threading.Thread(target=self._read, daemon=True).start()
        threading.Thread(target=lambda: self.stderr.extend(iter(self.proc.stderr.readline, b"")),  # type: ignore
                         daemon=True).start()

    def _read(self) -> None:
        out = self.proc.stdout
        assert out is not None
        while True:
            headers = {}
            while True:
                line = out.readline()
                if not line:
                    return
                line = line.strip()
                if not line:
                    break
                k, _, v = line.decode("ascii").partition(":")
                headers[k.strip().lower()] = v.strip()
            body = json.loads(out.read(int(headers["content-length"])))
            if "id" in body and "method" not in body:
                with self.lock:
                    q = self.responses.setdefault(body["id"], queue.Queue())
                q.put(body)
            elif "id" in body:  # a request from the server (e.g. workspace/configuration): answer null
                self._send({"jsonrpc": "2.0", "id": body["id"], "result": None})
            else:
                self.notifications.put(body)

    def _send(self, msg: dict[str, Any]) -> None:
        data = json.dumps(msg).encode("utf-8")
        assert self.proc.stdin is not None
        self.proc.stdin.write(b"Content-Length: %d\r\n\r\n" % len(data) + data)
        self.proc.stdin.flush()

    def request(self, method: str, params: Any) -> dict[str, Any]:
        """The whole response (``result`` or ``error``)."""
        i = next(self.ids)
        with self.lock:
            q = self.responses.setdefault(i, queue.Queue())
        self._send({"jsonrpc": "2.0", "id": i, "method": method, "params": params})
        return q.get(timeout=HANG)

    def result(self, method: str, params: Any) -> Any:
        r = self.request(method, params)
        assert "error" not in r, r
        return r["result"]

    def notify(self, method: str, params: Any) -> None:
        self._send({"jsonrpc": "2.0", "method": method, "params": params})

    def initialize(self, root: Path) -> dict[str, Any]:
        res = self.result("initialize", {"processId": os.getpid(), "rootUri": root.as_uri(),
                                         "capabilities": {}, "workspaceFolders": [{"uri": root.as_uri(),
                                                                                   "name": root.name}]})
        self.notify("initialized", {})
        return res

    def open(self, path: Path, text: str | None = None) -> str:
        uri = path.resolve().as_uri()
        self.notify("textDocument/didOpen", {"textDocument": {
            "uri": uri, "languageId": "tactic", "version": 1,
            "text": path.read_text(encoding="utf-8") if text is None else text}})
        return uri

    def change(self, uri: str, text: str, version: int = 2) -> None:
        self.notify("textDocument/didChange", {"textDocument": {"uri": uri, "version": version},
                                               "contentChanges": [{"text": text}]})

    def next_diagnostics(self, uri: str, accept: Any = None) -> list[dict[str, Any]]:
        """Wait for the next diagnostics published for ``uri`` (that ``accept`` takes, when given)."""
        while True:
            n = self.notifications.get(timeout=HANG)
            if n.get("method") == "textDocument/publishDiagnostics":
                self.diagnostics[n["params"]["uri"]] = n["params"]["diagnostics"]
                if n["params"]["uri"] == uri and (accept is None or accept(n["params"]["diagnostics"])):
                    return list(n["params"]["diagnostics"])

    def shutdown(self) -> int:
        self.result("shutdown", None)
        self.notify("exit", None)
        return self.proc.wait(timeout=HANG)

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=HANG)


def doc(uri: str, line: int, character: int) -> dict[str, Any]:
    return {"textDocument": {"uri": uri}, "position": {"line": line, "character": character}}
