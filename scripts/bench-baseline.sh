#!/usr/bin/env bash
# npm run bench:baseline [-- COMMIT] [-- --grid-1000]: the speed issue's rows for an older commit
# (default ece788f, where the issue's "now" figures were taken) and for this tree, side by side in
# one run, each pair run back to back (this VM drifts by 10-20 % from minute to minute, so only
# same-run ratios mean anything). The older commit is built in a git worktree under $TMPDIR (ccache
# makes a rebuild quick) and removed at the end; each tree runs its own CLI and wasm benches, and
# the two pages go through this tree's browser benches (--html). Prints one JSON line per
# measurement ({"bench":..., "impl":"baseline"|"head", ...}), then a table of head/baseline ratios.
set -euo pipefail
cd "$(dirname "$0")/.."
base=ece788f; grid1000=0
for a in "$@"; do
  case "$a" in --grid-1000) grid1000=1 ;; -*) echo "bench-baseline: unknown option $a" >&2; exit 2 ;; *) base="$a" ;; esac
done
bash scripts/setup.sh
bash scripts/build.sh >&2
bash scripts/build-app.sh >&2
wt=$(mktemp -d "${TMPDIR:-/tmp}/jf-baseline-XXXXXX")
lines=$(mktemp)
cleanup() { git worktree remove --force "$wt" >/dev/null 2>&1 || rm -rf "$wt"; }
trap cleanup EXIT
git worktree add --detach "$wt" "$base" >&2
ln -s "$PWD/node_modules" "$wt/node_modules"
(cd "$wt" && bash scripts/build.sh && bash scripts/build-app.sh) >&2
tag() { node -e 'const t=process.argv[1];for(const l of require("fs").readFileSync(0,"utf8").split("\n"))if(l.startsWith("{")){const o=JSON.parse(l);o.impl=t+":"+(o.impl??"");console.log(JSON.stringify(o))}' "$1"; }
dirOf() { if [ "$1" = baseline ]; then echo "$wt"; else echo "$PWD"; fi; }
elapsed() { local s e; s=$(date +%s.%N); "$@" >/dev/null; e=$(date +%s.%N); node -e "console.log((${e}-${s}).toFixed(3))"; }
for round in 1 2; do
  for side in baseline head; do
    dir=$(dirOf $side)
    # The paper's grid in the page, N = 100 (teaching mode, 2 workers).
    JOINTFIT_HTML="$dir/dist/jointfit.html" node tests/bench/browser_grid_bench.mjs --quick | tag $side >> "$lines"
    # The 208 MB C3D in the page, file -> axis (SARA alone).
    node tests/bench/browser_app_bench.mjs --large-only --quick --html "$dir/dist/jointfit.html" | tag $side >> "$lines"
    # SARA's estimate through each tree's own library (the baseline names it "sara", head "sara-analysis").
    (cd "$dir" && node tests/bench/wasm_bench.mjs --quick) | grep '"frames":100000' | grep -v sara-kept |
      sed 's/"bench":"sara-analysis"/"bench":"sara"/' | tag $side >> "$lines"
    # The wasm CLI's reproduce, 30 trials per cell, 2 threads.
    s=$(cd "$dir" && elapsed node web/cli/jointfit.mjs reproduce --trials 30 --seed 3 --out "$(mktemp)")
    echo "{\"bench\":\"reproduce-cli\",\"trials\":30,\"median_s\":$s}" | tag $side >> "$lines"
  done
done
if [ $grid1000 = 1 ]; then
  for side in baseline head; do
    dir=$(dirOf $side)
    JOINTFIT_HTML="$dir/dist/jointfit.html" node tests/bench/browser_grid_bench.mjs | grep '"trials":1000' | tag $side >> "$lines"
  done
fi
# Readers, once each: native (cold page cache) and wasm.
for side in baseline head; do
  dir=$(dirOf $side)
  (cd "$dir" && ./build-native/jointfit_native_bench_readers && node tests/bench/wasm_readers_bench.mjs) | grep '"read-c3d"\|"open-c3d"' | tag $side >> "$lines"
done
cat "$lines"
node -e '
const rows = require("fs").readFileSync(process.argv[1], "utf8").split("\n").filter(Boolean).map(JSON.parse);
const key = (r) => [r.bench, r.trials ?? "", r.frames ?? "", r.impl.split(":")[1]].join(" ");
const groups = new Map();
for (const r of rows) {
  const k = key(r), side = r.impl.split(":")[0];
  if (!groups.has(k)) groups.set(k, { baseline: [], head: [] });
  groups.get(k)[side].push(r.median_s ?? r.seconds);
}
console.log("row".padEnd(46) + "baseline".padEnd(20) + "head".padEnd(20) + "baseline/head");
for (const [k, g] of groups) {
  if (!g.baseline.length || !g.head.length) continue;
  const f = (a) => a.map((x) => x.toFixed(3)).join(" / ");
  const min = (a) => Math.min(...a);
  console.log(k.padEnd(46) + f(g.baseline).padEnd(20) + f(g.head).padEnd(20) + (min(g.baseline) / min(g.head)).toFixed(2) + "x");
}' "$lines"
