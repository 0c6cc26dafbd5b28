// The TextMate grammar tokenizes the library's files (tactics/, examples/) as VS Code would: vscode-textmate with
// the Oniguruma regex engine (WebAssembly). Checks the scopes of keywords, skill names, units, numbers,
// probabilities, strings and comments.
"use strict";
const { test } = require("node:test");
const assert = require("node:assert/strict");
const fs = require("node:fs");
const path = require("node:path");
const vsctm = require("vscode-textmate");
const oniguruma = require("vscode-oniguruma");

const HERE = path.resolve(__dirname, "..");
const REPO = path.resolve(HERE, "..", "..");
const GRAMMAR = path.join(HERE, "syntaxes", "tactic.tmLanguage.json");

const wasm = fs.readFileSync(path.join(path.dirname(require.resolve("vscode-oniguruma")), "onig.wasm"));
const onigLib = oniguruma.loadWASM(wasm.buffer.slice(wasm.byteOffset, wasm.byteOffset + wasm.byteLength)).then(() => ({
  createOnigScanner: (patterns) => new oniguruma.OnigScanner(patterns),
  createOnigString: (s) => new oniguruma.OnigString(s),
}));
const registry = new vsctm.Registry({
  onigLib,
  loadGrammar: async (scopeName) =>
    scopeName === "source.tactic" ? vsctm.parseRawGrammar(fs.readFileSync(GRAMMAR, "utf8"), GRAMMAR) : null,
});

/** Every token of a text: {line, text, scopes}. */
async function tokenize(text) {
  const grammar = await registry.loadGrammar("source.tactic");
  assert.ok(grammar, "the grammar loads");
  const out = [];
  let stack = vsctm.INITIAL;
  text.split("\n").forEach((line, i) => {
    const r = grammar.tokenizeLine(line, stack);
    let covered = 0;
    for (const t of r.tokens) {
      assert.equal(t.startIndex, covered, `tokens cover line ${i + 1} without gaps`);
      covered = Math.min(t.endIndex, line.length);
      out.push({ line: i, text: line.slice(t.startIndex, t.endIndex), scopes: t.scopes });
    }
    stack = r.ruleStack;
  });
  return out;
}

function libraryFiles() {
  const files = [];
  for (const dir of ["tactics", "examples"]) {
    for (const f of fs.readdirSync(path.join(REPO, dir)).sort()) {
      if (f.endsWith(".tactic") || f.endsWith(".scene")) files.push(path.join(REPO, dir, f));
    }
  }
  return files;
}

function scopesOf(tokens, text) {
  return tokens.filter((t) => t.text.trim() === text).map((t) => t.scopes[t.scopes.length - 1]);
}

test("the library has files to tokenize", () => {
  assert.ok(libraryFiles().length >= 10);
});

for (const file of libraryFiles()) {
  test(`tokenizes ${path.relative(REPO, file)}`, async () => {
    const text = fs.readFileSync(file, "utf8");
    const tokens = await tokenize(text);
    for (const t of tokens) {
      assert.equal(t.scopes[0], "source.tactic");
      // every comment line is a comment from its `#` on
      if (/^\s*#/.test(text.split("\n")[t.line]) && t.text.trim()) {
        assert.ok(t.scopes.some((s) => s.startsWith("comment.line")), `${t.text} on a comment line`);
      }
    }
    // keywords of the file's declarations
    for (const kw of ["tactic", "scene", "play", "playbook"]) {
      if (new RegExp(`^${kw} `, "m").test(text)) {
        assert.ok(scopesOf(tokens, kw).includes(`storage.type.${kw}.tactic`), `${kw} is a keyword`);
      }
    }
    // units after numbers
    const units = tokens.filter((t) => t.scopes.includes("keyword.other.unit.tactic")).map((t) => t.text);
    const written = [...text.replace(/#.*$/gm, "").matchAll(/\b[0-9.]+ (m\/s\^2|m\/s|rad\/s|deg|mm|cm|ms|m|s)\b/g)];
    assert.equal(units.length, written.length, "every quantity's unit is a unit");
  });
}

test("skill names, states, clauses, numbers and strings get their scopes", async () => {
  const text = fs.readFileSync(path.join(REPO, "tactics", "attacker.tactic"), "utf8");
  const tokens = await tokenize(text);
  assert.ok(scopesOf(tokens, "GetBall").every((s) => s === "entity.name.function.skill.tactic"));
  assert.ok(scopesOf(tokens, "Kick").includes("entity.name.function.skill.tactic"));
  assert.ok(scopesOf(tokens, "when").every((s) => s === "keyword.control.clause.tactic"));
  assert.ok(scopesOf(tokens, "state").every((s) => s === "storage.type.state.tactic"));
  assert.ok(scopesOf(tokens, "get_ball").includes("entity.name.function.state.tactic"));
  assert.ok(scopesOf(tokens, "ball_in").every((s) => s === "support.function.tactic"));
  assert.ok(scopesOf(tokens, "not").every((s) => s === "keyword.operator.logical.tactic"));
  assert.ok(scopesOf(tokens, "m/s").length >= 2);
  assert.ok(scopesOf(tokens, "m/s").every((s) => s === "keyword.other.unit.tactic"));
  assert.ok(scopesOf(tokens, "done").every((s) => s === "constant.language.tactic"));

  const kick = await tokenize("  state k = Kick(tolerance = 15 deg, speed = 2.5m/s) {\n    after 500ms -> k\n  }\n");
  assert.deepEqual(scopesOf(kick, "deg"), ["keyword.other.unit.tactic"]);
  assert.deepEqual(scopesOf(kick, "15"), ["constant.numeric.tactic"]);
  assert.deepEqual(scopesOf(kick, "m/s"), ["keyword.other.unit.tactic"]);
  assert.deepEqual(scopesOf(kick, "ms"), ["keyword.other.unit.tactic"]);
  assert.deepEqual(scopesOf(kick, "tolerance"), ["variable.parameter.tactic"]);

  const plays = await tokenize(fs.readFileSync(path.join(REPO, "tactics", "plays.tactic"), "utf8"));
  assert.ok(scopesOf(plays, '"passing.tactic"').includes("string.quoted.double.tactic"));
  assert.ok(scopesOf(plays, "use").includes("keyword.control.import.tactic"));
});

test("probabilities of branches and of expectations", async () => {
  const tokens = await tokenize(
    "tactic t() {\n  state a = Wait() {\n    when done: 0.8 -> a, 0.2 -> b\n  }\n}\n" +
      "scene check {\n  expect eventually has_ball within 2 s with probability >= 0.9 over 10 seeds\n}\n",
  );
  assert.deepEqual(scopesOf(tokens, "0.8"), ["constant.numeric.probability.tactic"]);
  assert.deepEqual(scopesOf(tokens, "0.2"), ["constant.numeric.probability.tactic"]);
  assert.deepEqual(scopesOf(tokens, "0.9"), ["constant.numeric.probability.tactic"]);
  assert.deepEqual(scopesOf(tokens, "probability"), ["keyword.control.expect.tactic"]);
  assert.deepEqual(scopesOf(tokens, "10"), ["constant.numeric.tactic"]);
  assert.deepEqual(scopesOf(tokens, "s"), ["keyword.other.unit.tactic"]);
});

test("qualified names of other files", async () => {
  const tokens = await tokenize("play p() {\n  role a = passing.passer()\n}\nscene s {\n  robot 0 at (0 m, 0 m) runs right.keeper()\n}\n");
  assert.deepEqual(scopesOf(tokens, "passing"), ["entity.name.namespace.tactic"]);
  assert.deepEqual(scopesOf(tokens, "passer"), ["entity.name.function.tactic"]);
  assert.deepEqual(scopesOf(tokens, "right.keeper"), ["entity.name.type.tactic.tactic"]);
});

test("the extension's manifest and language configuration fit together", () => {
  const pkg = JSON.parse(fs.readFileSync(path.join(HERE, "package.json"), "utf8"));
  const lang = pkg.contributes.languages[0];
  assert.deepEqual(lang.extensions, [".tactic", ".scene"]);
  const grammar = JSON.parse(fs.readFileSync(GRAMMAR, "utf8"));
  assert.equal(pkg.contributes.grammars[0].scopeName, grammar.scopeName);
  const conf = JSON.parse(fs.readFileSync(path.join(HERE, lang.configuration), "utf8"));
  assert.equal(conf.comments.lineComment, "#");
  assert.deepEqual(conf.brackets, [["{", "}"], ["(", ")"]]);
  assert.ok(new RegExp(conf.indentationRules.increaseIndentPattern).test("  state a = GetBall() {"));
  assert.ok(new RegExp(conf.indentationRules.decreaseIndentPattern).test("  }"));
});
