// The extension's way of starting the server: `tactic lsp --stdio` (vscode-languageclient adds `--stdio` for
// TransportKind.stdio), spoken to with the same JSON-RPC library the client uses (vscode-jsonrpc). Runs the
// server from this checkout (python3 -m tactic_dsl, PYTHONPATH at the repository).
"use strict";
const { test } = require("node:test");
const assert = require("node:assert/strict");
const cp = require("node:child_process");
const path = require("node:path");
const rpc = require("vscode-jsonrpc/node");

const REPO = path.resolve(__dirname, "..", "..", "..");
const PYTHON = process.env.PYTHON || "python3";

test("tactic lsp --stdio answers the extension's client", async () => {
  const env = { ...process.env, PYTHONPATH: REPO + (process.env.PYTHONPATH ? path.delimiter + process.env.PYTHONPATH : "") };
  const server = cp.spawn(PYTHON, ["-m", "tactic_dsl", "lsp", "--stdio"], { cwd: REPO, env });
  const conn = rpc.createMessageConnection(new rpc.StreamMessageReader(server.stdout), new rpc.StreamMessageWriter(server.stdin));
  const diagnostics = new Promise((resolve) => {
    conn.onNotification("textDocument/publishDiagnostics", (p) => resolve(p));
  });
  conn.listen();
  try {
    const root = "file://" + REPO;
    const init = await conn.sendRequest("initialize", { processId: process.pid, rootUri: root, capabilities: {} });
    assert.ok(init.capabilities.hoverProvider);
    assert.ok(init.capabilities.documentFormattingProvider);
    conn.sendNotification("initialized", {});
    const uri = root + "/tactics/typo.tactic";
    const text = "tactic t() {\n  start a\n  state a = GetBal()\n}\n";
    conn.sendNotification("textDocument/didOpen", { textDocument: { uri, languageId: "tactic", version: 1, text } });
    const d = await diagnostics;
    assert.equal(d.uri, uri);
    const e010 = d.diagnostics.find((x) => x.code === "E010");
    assert.deepEqual(e010.range, { start: { line: 2, character: 12 }, end: { line: 2, character: 18 } });
    const hover = await conn.sendRequest("textDocument/hover", { textDocument: { uri }, position: { line: 2, character: 8 } });
    assert.match(hover.contents.value, /state a = GetBal\(\)/);
    await conn.sendRequest("shutdown");
    conn.sendNotification("exit");
    const code = await new Promise((resolve) => server.on("exit", resolve));
    assert.equal(code, 0);
  } finally {
    conn.dispose();
    server.kill();
  }
});
