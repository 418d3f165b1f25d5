// The TORPL extension: starts `torpl lsp` for `*.torpl` files (and the cell
// files `*.cell.toml` that they name, for their diagnostics) and shows the
// Run lens's command.
import * as vscode from "vscode";
import {
  LanguageClient,
  LanguageClientOptions,
  ServerOptions,
} from "vscode-languageclient/node";

let client: LanguageClient | undefined;

export async function activate(context: vscode.ExtensionContext): Promise<void> {
  const command = vscode.workspace
    .getConfiguration("torpl")
    .get<string>("server.path", "torpl");
  const serverOptions: ServerOptions = {
    run: { command, args: ["lsp"] },
    debug: { command, args: ["lsp"] },
  };
  const clientOptions: LanguageClientOptions = {
    documentSelector: [{ scheme: "file", language: "torpl" }, { scheme: "untitled", language: "torpl" }],
  };
  client = new LanguageClient("torpl", "torpl lsp", serverOptions, clientOptions);
  context.subscriptions.push(client);
  await client.start();
}

export async function deactivate(): Promise<void> {
  if (client) {
    await client.stop();
  }
}
