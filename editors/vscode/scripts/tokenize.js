// Print the TextMate tokens of a file as JSON lines ({line, start, end, scopes}): used by editors/screenshot.py
// to colour its page with the extension's own grammar. Usage: node scripts/tokenize.js FILE
"use strict";
const fs = require("node:fs");
const path = require("node:path");
const vsctm = require("vscode-textmate");
const oniguruma = require("vscode-oniguruma");

const GRAMMAR = path.resolve(__dirname, "..", "syntaxes", "tactic.tmLanguage.json");
const wasm = fs.readFileSync(path.join(path.dirname(require.resolve("vscode-oniguruma")), "onig.wasm"));

async function main() {
  await oniguruma.loadWASM(wasm.buffer.slice(wasm.byteOffset, wasm.byteOffset + wasm.byteLength));
  const registry = new vsctm.Registry({
    onigLib: Promise.resolve({
      createOnigScanner: (p) => new oniguruma.OnigScanner(p),
      createOnigString: (s) => new oniguruma.OnigString(s),
    }),
    loadGrammar: async () => vsctm.parseRawGrammar(fs.readFileSync(GRAMMAR, "utf8"), GRAMMAR),
  });
  const grammar = await registry.loadGrammar("source.tactic");
  let stack = vsctm.INITIAL;
  fs.readFileSync(process.argv[2], "utf8").split("\n").forEach((line, i) => {
    const r = grammar.tokenizeLine(line, stack);
    for (const t of r.tokens) {
      console.log(JSON.stringify({ line: i, start: t.startIndex, end: Math.min(t.endIndex, line.length), scopes: t.scopes }));
    }
    stack = r.ruleStack;
  });
}
main();
