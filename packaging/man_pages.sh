#!/usr/bin/env bash
# The manual pages, made at build time by help2man from the programs' own --help (never kept by
# hand): goniocal(1), one goniocal-COMMAND(1) per command and subcommand (`goniocal completion
# --commands` lists them), goniocal-emulator(1) and goniocal-rig-emulator(1). Writes OUT_DIR/*.1.gz
# (gzip -9n, as Debian wants them) and nothing else there.
#   man_pages.sh VERSION OUT_DIR GONIOCAL EMULATOR RIG_EMULATOR
set -euo pipefail
version="$1" out="$2" goniocal="$3" emulator="$4" rig_emulator="$5"
help2man=$(command -v help2man) || { echo "man_pages.sh: help2man is not installed (tools/setup)" >&2; exit 1; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/bin" "$work/pages"

# page NAME DESCRIPTION PROGRAM [WORDS...]: NAME(1) from `PROGRAM WORDS... --help`.
page() {
  local name="$1" description="$2" program="$3"; shift 3
  local wrapper="$work/bin/$name"
  # help2man names the page after the program it runs: a wrapper per command.
  printf '#!/bin/sh\nexec %q' "$program" > "$wrapper"
  for word in "$@"; do printf ' %q' "$word" >> "$wrapper"; done
  printf ' "$@"\n' >> "$wrapper"
  chmod +x "$wrapper"
  {
    echo "[SEE ALSO]"
    if [[ "$name" == goniocal ]]; then
      echo ".BR goniocal-COMMAND (1)"
      echo "for each command (e.g."
      echo ".BR goniocal-run (1)),"
    else
      echo ".BR goniocal (1),"
    fi
    echo ".BR goniocal-emulator (1),"
    echo ".BR goniocal-rig-emulator (1);"
    echo "/usr/share/doc/goniocal/README.md and the other documents beside it."
  } > "$work/see-also"
  "$help2man" --no-info --no-discard-stderr --section=1 --version-string="$version" \
    --source="goniocal $version" --manual="goniocal manual" --name="$description" \
    --include="$work/see-also" --output="$work/pages/$name.1" "$wrapper"
  # help2man fills the Examples into one paragraph: put back one command line per line, as --help
  # shows them.
  { "$wrapper" --help 2>&1 || true; } | awk '/^Examples:/ {e = 1; next} e && /^  / {sub(/^  /, ""); print; next} {e = 0}' \
    > "$work/examples"
  awk -v examples="$work/examples" '
    function roff(line) {
      gsub(/\\/, "\\e", line); gsub(/-/, "\\-", line)
      if (line ~ /^[.\047]/) line = "\\&" line
      return line
    }
    /^\.SH EXAMPLES/ {
      print; print ".nf"; print ".RS"
      while ((getline line < examples) > 0) print roff(line)
      print ".RE"; print ".fi"; skip = 1; next
    }
    skip && /^\.SH / {skip = 0}
    !skip {print}' "$work/pages/$name.1" > "$work/page" && mv "$work/page" "$work/pages/$name.1"
  gzip -9n "$work/pages/$name.1"
}

"$goniocal" completion --commands > "$work/commands"
[[ -s "$work/commands" ]] || { echo "man_pages.sh: $goniocal listed no commands" >&2; exit 1; }
while IFS=$'\t' read -r command description; do  # "goniocal rig info<TAB>Identify the rig..."
  if [[ "$command" == goniocal ]]; then
    page goniocal "camera calibration on a two-axis rotary table" "$goniocal"
  else
    # shellcheck disable=SC2086
    page "${command// /-}" "$description" "$goniocal" ${command#goniocal }
  fi
done < "$work/commands"
page goniocal-emulator "the rig firmware on a simulated two-axis table" "$emulator"
page goniocal-rig-emulator "the emulated rig: firmware, table and GigE Vision camera" "$rig_emulator"

mkdir -p "$out"
rm -f "$out"/*.1.gz
mv "$work/pages"/*.1.gz "$out"/
echo "man_pages.sh: $(find "$out" -name '*.1.gz' | wc -l) manual pages in $out"
