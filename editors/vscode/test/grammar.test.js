// The TextMate grammar on every program of programs/ and tests/, with the
// engine VS Code uses (vscode-textmate and the Oniguruma regular expressions
// of vscode-oniguruma): every comment, keyword, string and number gets its
// scope.
const { test } = require("node:test");
const assert = require("node:assert");
const fs = require("node:fs");
const path = require("node:path");
const vsctm = require("vscode-textmate");
const oniguruma = require("vscode-oniguruma");

const root = path.join(__dirname, "..", "..", "..");
const wasm = fs.readFileSync(require.resolve("vscode-oniguruma/release/onig.wasm")).buffer;

async function grammar() {
  await oniguruma.loadWASM(wasm);
  const registry = new vsctm.Registry({
    onigLib: Promise.resolve({
      createOnigScanner: (sources) => new oniguruma.OnigScanner(sources),
      createOnigString: (s) => new oniguruma.OnigString(s),
    }),
    loadGrammar: async (scope) => {
      if (scope !== "source.torpl") return null;
      const file = path.join(__dirname, "..", "syntaxes", "torpl.tmLanguage.json");
      return vsctm.parseRawGrammar(fs.readFileSync(file, "utf8"), file);
    },
  });
  return registry.loadGrammar("source.torpl");
}

function programs(dir) {
  return fs.readdirSync(dir, { withFileTypes: true }).flatMap((e) => {
    const p = path.join(dir, e.name);
    if (e.isDirectory()) return programs(p);
    return e.name.endsWith(".torpl") ? [p] : [];
  });
}

const KEYWORDS = new Set(
  ("PROGRAM CELL END MACRO MOVE EMPTY HOLDING FROM TO VIA MINIMIZE TIME ENERGY PICKUP AT " +
    "PLACE ON WAIT FOR TIMEOUT START IF THEN ELSIF ELSE LOOP SELECT IN NEAREST WHERE HALT " +
    "OR AND NOT EQ NE FREE READY WORKING PICK-AND-PLACE").split(" "),
);

/** The scopes of each character of a line, and the grammar's state after it. */
function scopesOf(g, line, state) {
  const r = g.tokenizeLine(line, state);
  const at = new Array(line.length).fill(null);
  for (const t of r.tokens) {
    for (let i = t.startIndex; i < Math.min(t.endIndex, line.length); i++) at[i] = t.scopes;
  }
  return { at, state: r.ruleStack };
}

test("every program of programs/ and tests/ is highlighted", async () => {
  const g = await grammar();
  const files = [...programs(path.join(root, "programs")), ...programs(path.join(root, "tests"))];
  assert.ok(files.length > 40, `${files.length} programs`);
  let keywords = 0;
  for (const file of files) {
    let state = vsctm.INITIAL;
    const lines = fs.readFileSync(file, "latin1").split(/\r?\n|\r/);
    lines.forEach((line, n) => {
      const { at, state: next } = scopesOf(g, line, state);
      state = next;
      const where = `${path.relative(root, file)}:${n + 1}`;
      const has = (i, prefix) => at[i] && at[i].some((s) => s.startsWith(prefix));
      // Words outside comments and strings: keywords are scoped as such.
      const re = /PICK-AND-PLACE|[A-Za-z_][A-Za-z0-9_]*|"[^"]*"?|#.*|[0-9]+(\.[0-9]+)?/gi;
      let m;
      while ((m = re.exec(line))) {
        const word = m[0];
        const i = m.index;
        if (word.startsWith("#")) {
          assert.ok(has(i, "comment"), `${where}: comment ${at[i]}`);
          break;
        }
        if (word.startsWith('"')) {
          assert.ok(has(i, "string") || has(i, "constant.language.state"), `${where}: string ${word} ${at[i]}`);
        } else if (/^[0-9]/.test(word)) {
          assert.ok(has(i, "constant.numeric"), `${where}: number ${word} ${at[i]}`);
        } else if (KEYWORDS.has(word.toUpperCase())) {
          keywords++;
          const ok = has(i, "keyword") || has(i, "constant.language");
          assert.ok(ok, `${where}: keyword ${word} got ${at[i]}`);
        } else {
          assert.ok(!has(i, "keyword"), `${where}: the name ${word} is no keyword`);
        }
      }
    });
  }
  assert.ok(keywords > 500, `${keywords} keywords`);
});

test("macros, calls, devices by index and the paper's state names", async () => {
  const g = await grammar();
  const scope = (line, needle) => {
    const { at } = scopesOf(g, line, vsctm.INITIAL);
    return at[line.indexOf(needle)].join(" ");
  };
  assert.match(scope("MACRO serve(k)", "serve"), /entity\.name\.function\.macro/);
  assert.match(scope("  serve(i)", "serve"), /entity\.name\.function\.call/);
  assert.match(scope("MOVE EMPTY TO M[i+1]", "M["), /variable\.language\.device/);
  assert.match(scope('IF A EQ "not work-free" THEN', '"not'), /constant\.language\.state\.paper/);
  assert.match(scope("move empty to a", "empty"), /constant\.language/);
  assert.match(scope("FOR i = 0 TO N", "N"), /support\.constant\.line/);
});
