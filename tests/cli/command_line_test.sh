#!/usr/bin/env bash
# The command line as a new user meets it (issue 16, "The command line"): `Usage:` names
# goniocal, a mistyped command gets the nearest one suggested, every error is one line
# `goniocal: error: ...` with the documented exit code, -q/-v are taken by every command.
#   command_line_test.sh GONIOCAL CASE
set -euo pipefail
goniocal="$1"; case_name="$2"
work=$(mktemp -d /tmp/goniocal-command-line-XXXXXX)
trap 'rm -rf "$work"' EXIT

# shellcheck source=tests/cli/lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"  # fail, expect

# help_tree PATH: checks PATH's --help (saved as $work/help/PATH) and every command under it,
# one run of goniocal each; prints the paths it checked.
help_tree() {
  local path="$1" file
  file="$work/help/_${path// /_}"
  mkdir -p "$work/help"
  # shellcheck disable=SC2086
  "$goniocal" $path --help > "$file" 2>&1 || fail "$path --help failed: $(cat "$file")"
  echo "${path:-goniocal}"
  awk '/^Subcommands:/ {s = 1; next} s && /^  [a-z]/ {print $1} s && /^$/ {s = 0}' "$file" | while read -r sub; do
    [[ "$sub" == emulator ]] && continue  # its --help is goniocal-emulator's own
    help_tree "${path:+$path }$sub"
  done
}

case "$case_name" in
  usage)  # `Usage:` says goniocal, not the binary's path
    expect 0 "^Usage: goniocal \[OPTIONS\] SUBCOMMAND" "$goniocal" --help
    expect 0 "^Usage: goniocal solve " "$goniocal" solve --help
    expect 0 "^Usage: goniocal rig move " "$goniocal" rig move --help
    if grep -q "$goniocal" "$work/all"; then fail "the help names the binary's path: $(head -3 "$work/all")"; fi
    ;;
  typo)  # the nearest command is suggested, at every level
    expect 2 "^goniocal: error: 'slove' is not a command of goniocal; did you mean 'goniocal solve'\?" "$goniocal" slove
    expect 2 "did you mean 'goniocal rig status'\?" "$goniocal" rig stauts --port /dev/null
    expect 2 "did you mean 'goniocal chessboard detect'\?" "$goniocal" chessboard detetc x.png
    expect 2 "'xyzzy' is not a command of goniocal" "$goniocal" xyzzy
    if grep -q "did you mean" "$work/all"; then fail "a suggestion for a word near no command: $(cat "$work/all")"; fi
    ;;
  errors)  # CLI11's own errors in goniocal's one-line form, and library tags left out
    expect 2 "^goniocal: error: .*--bogus" "$goniocal" spot --bogus x.png
    expect 2 "^goniocal: error: .*observations" "$goniocal" solve
    expect 2 "^goniocal: error: .*--psi" "$goniocal" run --dry-run --psi 1 2
    printf '{"model": "paper", ' > "$work/torn.json"
    expect 3 "^goniocal: error: .*torn.json" "$goniocal" report "$work/torn.json"
    if grep -q "json.exception" "$work/err"; then fail "a library tag in the message: $(cat "$work/err")"; fi
    [[ $(wc -l < "$work/err") == 1 ]] || fail "the error is not one line: $(cat "$work/err")"
    # A torn PNG: libpng's own complaint goes into goniocal's one line.
    printf '\x89PNG\r\n\x1a\n\x00\x00\x00\x0dIHDR\x00\x00\x00\x10\x00\x00\x00\x10\x08\x00\x00' > "$work/torn.png"
    expect 3 "^goniocal: error: .*torn.png" "$goniocal" spot "$work/torn.png"
    [[ $(wc -l < "$work/err") == 1 ]] || fail "spot: the error is not one line: $(cat "$work/err")"
    expect 3 "torn.png: error: .*torn.png" "$goniocal" chessboard detect "$work/torn.png"
    if grep -q "^libpng" "$work/all"; then fail "libpng speaks for itself: $(cat "$work/all")"; fi
    ;;
  verbosity)  # -q and -v before or after any command (a sample of each level)
    for path in "solve" "rig move" "rig config get" "chessboard detect" "flash"; do
      # shellcheck disable=SC2086
      expect 0 "Usage: goniocal $path" "$goniocal" $path -q --help
      # shellcheck disable=SC2086
      expect 0 "Usage: goniocal $path" "$goniocal" -v $path --help
    done
    ;;
  help)  # every command's --help: an example, and defaults shown one way (=VALUE), not in prose
    help_tree "" > "$work/paths"
    while read -r path; do
      [[ "$path" == goniocal ]] && path=""
      file="$work/help/_${path// /_}"
      grep -q "^Examples:" "$file" || fail "${path:-goniocal} --help has no examples: $(cat "$file")"
      grep -Eq "^  goniocal ${path:+$path( |\$)}" "$file" || fail "${path:-goniocal} --help: no example of it: $(cat "$file")"
      if grep -Ein "\(default|default:|defaults? (is|to) " "$file"; then fail "${path:-goniocal} --help states a default in prose"; fi
    done < "$work/paths"
    [[ $(wc -l < "$work/paths") -gt 20 ]] || fail "only $(wc -l < "$work/paths") commands found"
    ;;
  inputs)  # numbers refused at the flag (exit 2, naming it), a CSV with a byte-order mark read
    for value in inf -1 0 nan 1e999; do
      expect 2 "^goniocal: error: --pixel-pitch-um" "$goniocal" solve x.csv -o r.json --image-size 2048x2048 \
        --pixel-pitch-um "$value" --focal-mm 25
    done
    expect 2 "^goniocal: error: --focal-mm" "$goniocal" solve x.csv -o r.json --image-size 2048x2048 --pixel-pitch-um 5.5 --focal-mm inf
    expect 2 "^goniocal: error: --noise-px" "$goniocal" simulate -o "$work/o.csv" --noise-px -0.1
    expect 2 "^goniocal: error: --min-snr" "$goniocal" spot x.png --min-snr inf
    expect 2 "^goniocal: error: --square-mm" "$goniocal" pattern -o "$work/b.svg" --square-mm -40
    "$goniocal" simulate -o "$work/obs.csv" --grid -3:3:3 > /dev/null
    printf '\xef\xbb\xbf' | cat - "$work/obs.csv" > "$work/bom.csv"
    expect 0 "model paper" "$goniocal" solve "$work/bom.csv" -o "$work/r.json" --image-size 2048x2048 --pixel-pitch-um 5.5 --focal-mm 25
    # A huge number is printed briefly, not as three hundred digits.
    expect 2 "^goniocal: error: --pixel-pitch-um" "$goniocal" solve x.csv -o r.json --image-size 2048x2048 \
      --pixel-pitch-um "-$(printf '9%.0s' $(seq 400))" --focal-mm 25
    [[ $(wc -c < "$work/err") -lt 200 ]] || fail "a long number printed in full: $(cat "$work/err")"
    ;;
  simulate_limit)  # a grid beyond the limit is refused before anything is made; big ones show progress
    expect 2 "^goniocal: error: .*--max-observations" "$goniocal" simulate -o "$work/o.csv" --grid -90:90:0.01
    [[ ! -e "$work/o.csv" ]] || fail "a refused simulation wrote its output"
    expect 0 "simulate: .*positions" "$goniocal" simulate -o "$work/o.csv" --grid -10:10:0.04
    ;;
  stdout)  # -o - writes stdout where the output is one document, and is refused elsewhere
    expect 0 "^point,psi_deg,phi_deg,u,v" "$goniocal" simulate -o - --grid -3:3:3
    grep -q "observations written to stdout" "$work/err" || fail "no note on stderr: $(cat "$work/err")"
    "$goniocal" simulate -o "$work/obs.csv" --grid -3:3:3 > /dev/null
    expect 2 "^goniocal: error: -o -: " "$goniocal" solve "$work/obs.csv" -o - --image-size 2048x2048 \
      --pixel-pitch-um 5.5 --focal-mm 25
    expect 2 "^goniocal: error: -o -: " "$goniocal" pattern -o -
    [[ ! -e ./- ]] || fail "a file named - was written"
    expect 2 "--dir" "$goniocal" report "$work/r.json" -o "$work/report"
    ;;
  quiet)  # -q: nothing on stderr but errors; -v: also what was written
    expect 0 "^point," "$goniocal" -q simulate -o - --grid -3:3:3
    [[ ! -s "$work/err" ]] || fail "-q still said: $(cat "$work/err")"
    expect 0 "wrote .*obs.csv" "$goniocal" simulate -v -o "$work/obs.csv" --grid -3:3:3
    ;;
  *) fail "unknown case" ;;
esac
echo "command_line_test ($case_name): passed"
