#!/bin/sh
# Runs one static checker over the C sources (and the headers they include) of some source
# directories, as compiled in a build's compile_commands.json. Exit 0 only when it finds nothing.
#   static_check.sh clang-tidy|cppcheck TOOL_PATH SOURCE_DIR BINARY_DIR DIR...
# DIRs are relative to SOURCE_DIR (e.g. firmware/core firmware/include). The clang-tidy checks
# are chosen in SOURCE_DIR/.clang-tidy; the cppcheck ones below. Suppressions live in the code, as
# `NOLINT(check)` / `cppcheck-suppress id` comments that say why.
set -eu
kind=$1 tool=$2 src=$3 bin=$4
shift 4
db=$bin/compile_commands.json
case $tool in
  *NOTFOUND*|"") echo "static_check: $kind is not installed (tools/setup installs it)" >&2; exit 1 ;;
esac
if [ ! -f "$db" ]; then
  echo "static_check: $db is missing (configure with CMAKE_EXPORT_COMPILE_COMMANDS=ON)" >&2
  exit 1
fi

# The translation units of DIRs, from the compile database ("file": "/abs/path.c" lines).
files=$(sed -n 's/^ *"file": *"\(.*\.c\)".*/\1/p' "$db" | sort -u | while read -r f; do
  for d in "$@"; do
    case $f in "$src/$d"/*) echo "$f"; break ;; esac
  done
done)
if [ -z "$files" ]; then
  echo "static_check: no C sources under $* in $db" >&2
  exit 1
fi

status=0
case $kind in
  clang-tidy)
    # One process per file: clang-tidy 14 carries analyzer state from one file to the next and
    # then reports a va_list it has not seen initialised (valist.Uninitialized) in the second.
    headers=$(printf '%s|' "$@")
    for f in $files; do
      echo "clang-tidy ${f#"$src"/}"
      out=$("$tool" -p "$bin" --quiet --warnings-as-errors='*' --header-filter="^$src/(${headers%|})/" \
        "$f" 2>&1) || status=1
      printf '%s\n' "$out" | grep -v '^[0-9]* warnings generated\.$' || true
    done
    ;;
  cppcheck)
    filters=""
    set -f # the filters are cppcheck's globs, not the shell's
    for d in "$@"; do filters="$filters --file-filter=$src/$d/*"; done
    # shellcheck disable=SC2086
    "$tool" --project="$db" $filters --enable=warning,style,performance,portability --inconclusive \
      --inline-suppr --suppress=missingIncludeSystem --error-exitcode=1 --quiet || status=1
    ;;
  *) echo "static_check: unknown checker '$kind'" >&2; exit 2 ;;
esac
if [ "$status" -ne 0 ]; then echo "static_check: $kind found problems in $* (see above)" >&2; fi
exit "$status"
