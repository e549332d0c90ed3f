#!/usr/bin/env bash
# What `cmake --install` lays out, run from the installed files only (issue 19): the programs, one
# manual page per command, the bash completion, the firmware image that `goniocal flash` finds
# without a path, the docs. The Debian packages themselves: tools/package-test.
#   install_test.sh BUILD_DIR VERSION CASE      CASE: layout | man_pages | completion | flash
set -euo pipefail
build="$1"; version="$2"; case_name="$3"
work=$(mktemp -d /tmp/goniocal-install-XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL ($case_name): $*" >&2; exit 1; }

prefix="$work/root/usr"
cmake --install "$build" --prefix "$prefix" > "$work/install.log" 2>&1 || fail "cmake --install: $(cat "$work/install.log")"
goniocal="$prefix/bin/goniocal"

case "$case_name" in
  layout)  # FHS paths (GNUInstallDirs), nothing outside the prefix
    for f in bin/goniocal bin/goniocal-emulator bin/goniocal-rig-emulator \
             share/man/man1/goniocal.1.gz share/man/man1/goniocal-solve.1.gz share/man/man1/goniocal-run.1.gz \
             share/bash-completion/completions/goniocal share/doc/goniocal/README.md \
             share/doc/goniocal/copyright share/doc/goniocal/changelog.gz share/doc/goniocal-firmware/copyright \
             share/goniocal/firmware/goniocal-fw-stm32f4.elf share/goniocal/firmware/goniocal-fw-stm32f4.bin \
             share/goniocal/firmware/goniocal-fw-stm32f4.hex share/goniocal/firmware/goniocal-fw-stm32f4.json \
             lib/udev/rules.d/60-goniocal-rig.rules; do
      [[ -e "$prefix/$f" ]] || fail "not installed: $f ($(find "$work/root" -type f | sed "s|$work/root||" | sort | tr '\n' ' '))"
    done
    outside=$(grep -E '^-- (Installing|Up-to-date): ' "$work/install.log" | grep -v -- " $prefix/" || true)
    [[ -z "$outside" ]] || fail "installed outside the prefix: $outside"
    [[ "$("$goniocal" --version | head -n 1)" == "goniocal $version" ]] || fail "installed goniocal --version: $("$goniocal" --version)"
    "$prefix/bin/goniocal-emulator" --help 2>&1 | grep -q "^usage: goniocal-emulator" || fail "goniocal-emulator --help"
    # The firmware's version record beside the image says what the image says.
    python3 - "$prefix/share/goniocal/firmware" "$version" <<'PY' || fail "the firmware's record JSON"
import hashlib, json, os, sys
d, version = sys.argv[1], sys.argv[2]
record = json.load(open(os.path.join(d, "goniocal-fw-stm32f4.json")))
assert record["firmware_version"] == version, record
assert record["board_name"] == "goniocal-f405", record
for name, digest in record["sha256"].items():
    assert hashlib.sha256(open(os.path.join(d, name), "rb").read()).hexdigest() == digest, name
assert os.path.getsize(os.path.join(d, "goniocal-fw-stm32f4.bin")) == record["image_size"], record
PY
    ;;
  man_pages)  # one page per command, made from its --help: its options and examples are in it
    "$goniocal" completion --commands > "$work/commands"
    (( $(wc -l < "$work/commands") > 20 )) || fail "too few commands listed: $(cat "$work/commands")"
    while IFS=$'\t' read -r command description; do
      page="$prefix/share/man/man1/${command// /-}.1.gz"
      [[ -f "$page" ]] || fail "no manual page for '$command': $page"
      # The page's roff with its escapes undone (one man -l below renders a page whole).
      zcat "$page" | sed 's/\\-/-/g; s/\\e/\\/g; s/\\(aq/'"'"'/g' > "$work/page" || fail "$page does not decompress"
      grep -q '^\.SH NAME' "$work/page" && grep -q '^\.SH EXAMPLES' "$work/page" || fail "$page has no NAME or EXAMPLES"
      grep -qF -- "${description:0:40}" "$work/page" || fail "$page lacks its description '$description'"
      # shellcheck disable=SC2086
      "$goniocal" ${command#goniocal} --help > "$work/help"
      sed -n '/^Examples:/,/^$/p' "$work/help" | sed -n 's/^  //p' | while read -r example; do
        grep -qF -- "$example" "$work/page" || fail "$page lacks the example '$example'"
      done
    done < "$work/commands"
    MANWIDTH=200 man -l "$prefix/share/man/man1/goniocal-solve.1.gz" > "$work/solve" 2>/dev/null || fail "man -l goniocal-solve"
    grep -q "^NAME" "$work/solve" && grep -q -- "--image-size" "$work/solve" && grep -q "^EXAMPLES" "$work/solve" \
      || fail "goniocal-solve(1) as man shows it: $(head -20 "$work/solve")"
    for program in goniocal-emulator goniocal-rig-emulator; do
      MANWIDTH=200 man -l "$prefix/share/man/man1/$program.1.gz" 2>/dev/null > "$work/$program.man" || fail "man -l $program"
      grep -q "usage: $program \[OPTION\]" "$work/$program.man" && grep -q -- "--plant FILE" "$work/$program.man" \
        || fail "$program(1) lacks its usage or its options"
    done
    ;;
  completion)  # the installed script completes commands, subcommands, flags and flag values
    script="$prefix/share/bash-completion/completions/goniocal"
    bash -n "$script" || fail "the completion script does not parse"
    # One bash for every query (a line of words; a trailing space completes an empty word): each
    # answer is the sorted completions on one line.
    cat > "$work/complete.sh" <<'SH'
source "$1"
while IFS= read -r line; do
  read -r -a COMP_WORDS <<< "$line"
  [[ "$line" == *" " ]] && COMP_WORDS+=("")
  COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
  _goniocal
  printf '%s\n' "${COMPREPLY[@]}" | grep -v '^$' | sort | tr '\n' ' ' | sed 's/ $//'
  echo
done
SH
    : > "$work/queries"; : > "$work/wanted"
    # query WORDS WANTED MODE: MODE exact (the answer is WANTED) or has (it holds every word of WANTED)
    query() { printf '%s\n' "$1" >> "$work/queries"; printf '%s\t%s\n' "$3" "$2" >> "$work/wanted"; }
    query "goniocal s" "serve simulate solve spot" exact
    query "goniocal sol" "solve" exact
    query "goniocal solve --model " "full paper" exact
    query "goniocal -v solve --image-size 2048x2048 --model f" "full" exact
    query "goniocal flash --entry=l" "lines" exact
    query "goniocal rig move --port /dev/ttyUSB0 --ps" "--psi" exact
    query "goniocal run --qu" "--quiet" exact
    # Every command's subcommands and flags, as its --help lists them.
    "$goniocal" completion --commands | cut -f1 > "$work/commands"
    while read -r command; do
      # shellcheck disable=SC2086
      "$goniocal" ${command#goniocal} --help > "$work/help"
      subs=$(awk '/^Subcommands:/ {s = 1; next} s && /^  [a-z]/ {print $1} s && /^$/ {s = 0}' "$work/help" | tr '\n' ' ')
      [[ -z "$subs" ]] || query "$command " "$subs" has
      for flag in $(grep -oE '^  (-[a-z],)?--[a-z][a-z0-9-]*' "$work/help" | sed 's/^  //; s/^-[a-z],//'); do
        query "$command $flag" "$flag" has
      done
    done < "$work/commands"
    bash "$work/complete.sh" "$script" < "$work/queries" > "$work/answers"
    [[ $(wc -l < "$work/answers") == $(wc -l < "$work/queries") ]] || fail "not one answer per query: $(tail -3 "$work/answers")"
    while IFS=$'\t' read -r words mode wanted answer; do
      if [[ "$mode" == exact ]]; then
        [[ "$answer" == "$wanted" ]] || fail "completing '$words': '$answer', wanted '$wanted'"
      else
        for w in $wanted; do [[ " $answer " == *" $w "* ]] || fail "completing '$words': no '$w' in '$answer'"; done
      fi
    done < <(paste "$work/queries" "$work/wanted" "$work/answers")
    (( $(wc -l < "$work/queries") > 100 )) || fail "only $(wc -l < "$work/queries") completions checked"
    ;;
  flash)  # `goniocal flash` finds the installed image, and says plainly when there is none
    "$goniocal" flash --dry-run --json > "$work/out" 2> "$work/err" || fail "flash --dry-run: $(cat "$work/err")"
    python3 - "$work/out" "$prefix/share/goniocal/firmware/goniocal-fw-stm32f4.elf" "$version" <<'PY' || fail "flash --dry-run --json: $(cat "$work/out")"
import json, os, sys
out = json.load(open(sys.argv[1]))
assert os.path.realpath(out["image"]) == os.path.realpath(sys.argv[2]), out
assert out["image_firmware_version"] == sys.argv[3] and out["dry_run"] is True, out
assert out["sectors_to_erase"] == [0, 1] or out["sectors_to_erase"][0] == 0, out
PY
    "$goniocal" flash --dry-run > "$work/out" || fail "flash --dry-run (text)"
    grep -q "^would flash .*goniocal-fw-stm32f4.elf (firmware $version" "$work/out" || fail "flash --dry-run says: $(cat "$work/out")"
    # A prefix moved as a whole still finds its own image.
    mv "$work/root" "$work/moved"
    "$work/moved/usr/bin/goniocal" flash --dry-run > "$work/out" || fail "flash --dry-run after moving the prefix"
    grep -q "$work/moved/usr/share/goniocal/firmware/goniocal-fw-stm32f4.elf" "$work/out" || fail "moved: $(cat "$work/out")"
    # Without the firmware package: a usage error naming where it looked.
    rm -r "$work/moved/usr/share/goniocal/firmware"
    rc=0; "$work/moved/usr/bin/goniocal" flash --dry-run > "$work/out" 2> "$work/err" || rc=$?
    [[ $rc == 2 ]] || fail "no installed image: exit $rc, wanted 2: $(cat "$work/err")"
    grep -q "^goniocal: error: no firmware image given and none is installed (looked for $work/moved/usr/share/goniocal/firmware/goniocal-fw-stm32f4.elf.*goniocal-firmware" "$work/err" \
      || fail "no installed image: $(cat "$work/err")"
    # A real flash still needs a port.
    rc=0; "$work/moved/usr/bin/goniocal" flash "$build/firmware-stm32f4/firmware/port/stm32f4/goniocal-fw-stm32f4.elf" > /dev/null 2> "$work/err" || rc=$?
    [[ $rc == 2 ]] && grep -q -- "--port is required" "$work/err" || fail "flash without --port: exit $rc: $(cat "$work/err")"
    ;;
  *) fail "unknown case" ;;
esac
