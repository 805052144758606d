// Starts drkl-lsp for .drkl and .ofn files (the binary path is the `drkl.server.path` setting).
const vscode = require("vscode");
const { LanguageClient, TransportKind } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const config = vscode.workspace.getConfiguration("drkl");
  const command = config.get("server.path", "drkl-lsp");
  const serverOptions = { command, transport: TransportKind.stdio };
  const clientOptions = {
    // When the rule base's tests run (their failures are diagnostics, their results lenses).
    initializationOptions: { runTests: config.get("tests.run", "onSave") },
    // Rule files, and the ontology's .ofn files: hover, highlights, references and renames
    // of a term work from its name there too.
    documentSelector: [
      { scheme: "file", language: "drkl" },
      { scheme: "file", pattern: "**/*.ofn" },
    ],
    // Rules, ontology and the project file: a changed drkl.toml reloads the project.
    synchronize: {
      fileEvents: [
        vscode.workspace.createFileSystemWatcher("**/*.{drkl,ofn}"),
        vscode.workspace.createFileSystemWatcher("**/drkl.toml"),
      ],
    },
  };
  client = new LanguageClient("drkl", "DRKL", serverOptions, clientOptions);
  context.subscriptions.push(client);
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
