#!/usr/bin/env bash
# The relocatable install: `cmake --install` into a prefix whose path has spaces, quotes and
# non-ASCII letters, the tree then moved elsewhere; the installed bacsim finds its shipped
# scenarios and report scripts relative to itself (nothing points into the source or build tree),
# and draws the report into an output folder with such a name (the report is started with an
# argument vector, no shell).
#   test_install.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$(realpath "$1")"
src="$(realpath "$2")"
tmp="$(mktemp -d /tmp/bacsim_install.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
prefix="$tmp/pré fix 'one'"
cmake --install "$build" --prefix "$prefix" >/dev/null
moved="$tmp/moved \"twö\" it's"
mv "$prefix" "$moved"
bin="$moved/bin/bacsim"
[ -x "$bin" ] || fail "no bin/bacsim in the install tree"
for f in share/bacsim/scenarios/paper.yaml share/bacsim/report/make_report.py share/bacsim/report/make_sweep_report.py; do
  [ -f "$moved/$f" ] || fail "$f not installed"
done
# A shipped scenario is looked up under the moved prefix, never in the source tree.
out=$("$bin" run no-such-scenario --out "$tmp/x" 2>&1) && fail "unknown scenario accepted"
grep -qF "$moved/share/bacsim/scenarios/no-such-scenario.yaml" <<<"$out" || fail "lookup not under the prefix: $out"
grep -qF "$src" <<<"$out" && fail "the installed bacsim looked into the source tree: $out"
# A short run whose scenario builds on the installed `paper`, the report drawn into a folder
# named with a quote, spaces and unicode (a shell would have broken on it).
cat >"$tmp/short.yaml" <<YAML
base: $moved/share/bacsim/scenarios/paper.yaml
camera: {render: false}
protocol: {tracks: 2, aided_s: 3.0, open_loop_s: 1.0, calibration_s: 12.0, stage_a: truth}
YAML
dest="$tmp/out 'x'; touch $tmp/PWNED; ü"
(cd / && "$bin" run "$tmp/short.yaml" --out "$dest" --quiet >/dev/null)
[ -f "$dest/report.html" ] || fail "no report.html in '$dest'"
[ -f "$dest/fig_errors.png" ] || fail "no figures in '$dest'"
[ ! -e "$tmp/PWNED" ] || fail "the output path was run by a shell"
grep -q "bacsim report" "$dest/report.html" || fail "report.html is not the bacsim report"
# The Python module, when built: importable from the moved prefix's dist-packages alone (never the
# build tree), and it reads the run folder just written.
if [ -f "$build/python/bacsim/__init__.py" ]; then
  py="$(sed -n 's/^BACSIM_PYTHON3:[A-Z]*=//p' "$build/CMakeCache.txt")"
  site="$moved/lib/python3/dist-packages"
  [ -f "$site/bacsim/__init__.py" ] || fail "the Python module is not installed in $site"
  got=$(cd / && PYTHONPATH="$site" PYTHONDONTWRITEBYTECODE=1 "$py" -c '
import sys, bacsim
print(bacsim.__file__)
print(len(bacsim.read_run(sys.argv[1]).tracks))' "$dest") || fail "the installed module does not import: $got"
  grep -qF "$site/bacsim/__init__.py" <<<"$got" || fail "imported bacsim is not the installed one: $got"
  [ "$(tail -n1 <<<"$got")" = 2 ] || fail "the installed module read $(tail -n1 <<<"$got") tracks, not 2"
fi
echo "PASS: installed bacsim moved to '$moved' finds its data and draws the report into '$dest'"
