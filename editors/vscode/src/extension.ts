// The VS Code side of `tactic lsp`: start the server for .tactic and .scene files and restart it on request.
import * as vscode from "vscode";
import { LanguageClient, LanguageClientOptions, ServerOptions, TransportKind } from "vscode-languageclient/node";

let client: LanguageClient | undefined;

function makeClient(): LanguageClient {
  const cfg = vscode.workspace.getConfiguration("tactic");
  const command = cfg.get<string>("server.command", "tactic");
  const args = cfg.get<string[]>("server.args", ["lsp"]);
  // TransportKind.stdio: the client talks over stdin/stdout and passes `--stdio`, which `tactic lsp` accepts.
  const serverOptions: ServerOptions = { command, args, transport: TransportKind.stdio };
  const clientOptions: LanguageClientOptions = {
    documentSelector: [
      { scheme: "file", language: "tactic" },
      { scheme: "untitled", language: "tactic" },
    ],
    synchronize: { fileEvents: vscode.workspace.createFileSystemWatcher("**/*.{tactic,scene}") },
  };
  return new LanguageClient("tactic", "Tactic language server", serverOptions, clientOptions);
}

export async function activate(context: vscode.ExtensionContext): Promise<void> {
  client = makeClient();
  context.subscriptions.push(
    vscode.commands.registerCommand("tactic.restartServer", async () => {
      if (client) {
        await client.stop();
      }
      client = makeClient();
      await client.start();
    }),
  );
  try {
    await client.start();
  } catch (err) {
    void vscode.window.showErrorMessage(
      `Cannot start the tactic language server (${String(err)}). Install it with ` +
        "`pip install 'tactic-dsl[lsp]'` or set `tactic.server.command`.",
    );
  }
}

export function deactivate(): Thenable<void> | undefined {
  return client?.stop();
}
