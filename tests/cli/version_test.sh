#!/bin/sh
# `goniocal --version` and `goniocal --version --json` name the version, the git commit of the
# source tree, the build date and the libraries built against. usage: version_test.sh GONIOCAL SOURCE_DIR
set -eu
G=$1
SRC=$2
out=$("$G" --version)
echo "$out" | grep -Eq '^goniocal [0-9]+\.[0-9]+\.[0-9]+$' || { echo "FAIL: first line: $out"; exit 1; }
echo "$out" | grep -Eq '^git commit ([0-9a-f]{40}(-dirty)?|unknown)$' || { echo "FAIL: commit: $out"; exit 1; }
echo "$out" | grep -Eq '^built [0-9]{4}-[0-9]{2}-[0-9]{2}$' || { echo "FAIL: date: $out"; exit 1; }
for lib in ceres opencv aravis libserialport; do
  echo "$out" | grep -Eq "^$lib [0-9]+\.[0-9]+" || { echo "FAIL: no $lib version: $out"; exit 1; }
done
head=$(git -C "$SRC" rev-parse HEAD 2>/dev/null || true)
if [ -n "$head" ]; then
  echo "$out" | grep -q "^git commit $head" || { echo "FAIL: built from $head, says: $out"; exit 1; }
fi
"$G" --version --json | /usr/bin/python3 -c "
import json, sys
v = json.load(sys.stdin)
assert set(v) == {'version', 'git_commit', 'build_date', 'libraries'}, v
assert set(v['libraries']) >= {'ceres', 'opencv', 'aravis', 'libserialport'}, v
assert v['libraries']['opencv'].startswith('4.'), v
"
"$G" version --json | /usr/bin/python3 -c "import json, sys; assert 'git_commit' in json.load(sys.stdin)"
echo "version_test: all passed"
