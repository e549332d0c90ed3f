#!/usr/bin/env bash
# Bad input to every program, where no other test shows it: the documented exit code (README)
# and a message that names the file, row, key or flag; and outputs written whole or not at all.
#   bad_input_test.sh GONIOCAL EMULATOR RIG_EMULATOR CASE
# (the table in docs/RELIABILITY.md says which test covers each input)
set -euo pipefail
goniocal="$1"; emulator="$2"; rig_emulator="$3"; case_name="$4"
work=$(mktemp -d /tmp/goniocal-bad-input-XXXXXX)
trap 'rm -rf "$work"' EXIT

# shellcheck source=tests/cli/lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"  # fail, expect

# The emulators run until stopped when their input is good: `timeout` ends them should a case
# that must fail not fail (exit 124 then fails the case).

# Simulated observations (3x3 grid) and their ground truth.
simulate() {
  "$goniocal" simulate -o "$work/obs.csv" --truth "$work/truth.json" --grid -3:3:3 > /dev/null
}

case "$case_name" in
  flags)  # command-line arguments: exit 2, naming the flag
    expect 2 "--bogus" "$goniocal" spot --bogus x.png
    expect 2 "psi" "$goniocal" run --dry-run --psi 1 2
    expect 2 "psi.*FROM <= TO" "$goniocal" run --dry-run --psi 5 1 1
    expect 2 "trigger-line" "$goniocal" run --trigger-line 9 --dry-run
    expect 2 "--dir" "$goniocal" run --port /dev/null --camera replay:/tmp
    expect 2 "image-size|required" "$goniocal" solve x.csv -o r.json
    expect 2 "" "$goniocal" no-such-command
    expect 2 "needs a number" timeout 20 "$emulator" --speed fast
    expect 2 "unknown argument '--bogus'" timeout 20 "$emulator" --bogus
    expect 2 "link-drop needs a probability 0..1, got '2'" timeout 20 "$emulator" --inject "link-drop 2"
    expect 2 "unknown command 'wobble'" timeout 20 "$emulator" --inject "wobble"
    expect 2 "disconnect-every needs SECONDS" timeout 20 "$emulator" --inject "disconnect-every 1 5000"
    expect 2 "camera-drop" timeout 20 "$rig_emulator" --camera-drop lots
    ;;
  plan)  # plan JSON: exit 3 naming the file and the key
    printf '{"psi": {"from_deg": -2, "to_deg": 2, "step_deg": 1}, "wobble": 1}\n' > "$work/plan.json"
    expect 3 "plan.json.*wobble" "$goniocal" run "$work/plan.json" --dry-run
    printf '{"psi": {"from_deg": -2, "to_deg": 2, "step_deg": -1}}\n' > "$work/plan.json"
    expect 3 "plan.json.*step" "$goniocal" run "$work/plan.json" --dry-run
    printf '{"psi": ' > "$work/plan.json"
    expect 3 "plan.json" "$goniocal" run "$work/plan.json" --dry-run
    ;;
  result_json)  # RESULT.json read by report and compare: exit 3 naming the file
    simulate
    printf '{"model": "paper", ' > "$work/torn.json"
    expect 3 "torn.json" "$goniocal" report "$work/torn.json" --dir "$work/report"
    [[ ! -e "$work/report/report.md" ]] || fail "a report was written from a torn RESULT.json"
    printf '[1, 2, 3]\n' > "$work/array.json"
    expect 3 "array.json" "$goniocal" compare "$work/truth.json" "$work/array.json"
    expect 3 "missing.json" "$goniocal" report "$work/missing.json"
    ;;
  plant_and_scene)  # the emulators' plant and scene files: exit 3 naming the file and the key
    printf '{"axes": {"psi": {"natural_hz": 18, "wobble": 1}}}\n' > "$work/plant.json"
    expect 3 "plant.json.*wobble" timeout 20 "$emulator" --plant "$work/plant.json"
    printf '{"axes": {"psi": {"natural_hz": "fast"}}}\n' > "$work/plant.json"
    expect 3 "plant.json.*natural_hz" timeout 20 "$emulator" --plant "$work/plant.json"
    printf '{"intrinsics": {"ax": 4500}, "wobble": true}\n' > "$work/scene.json"
    expect 3 "scene.json.*wobble" timeout 20 "$rig_emulator" --scene "$work/scene.json"
    printf '{"points": [{"id": "L1", "distance_m": -1, "direction": [0, 0, 1]}]}\n' > "$work/scene.json"
    expect 3 "scene.json.*distance_m" timeout 20 "$rig_emulator" --scene "$work/scene.json"
    ;;
  run_directory)  # --resume and --dir: a missing, foreign or damaged run directory
    expect 3 "plan '.*no-such-run/plan.json' cannot be opened" "$goniocal" run --resume --dir "$work/no-such-run" \
      --port /dev/null --camera replay:/tmp
    mkdir -p "$work/run"
    printf '{"psi": {"from_deg": -1, "to_deg": 1, "step_deg": 1}, "phi": {"from_deg": -1, "to_deg": 1, "step_deg": 1}}\n' \
      > "$work/run/plan.json"
    printf 'not a journal line\n{"index": 1}\n' > "$work/run/journal"
    cp "$work/run/journal" "$work/journal.before"
    expect 3 "journal '.*/run/journal' line 1: no checksum" "$goniocal" run --resume --dir "$work/run" \
      --port /dev/null --camera replay:/tmp --no-progress
    cmp -s "$work/run/journal" "$work/journal.before" || fail "a corrupt journal was rewritten"
    expect 2 "already holds a journal.*--resume" "$goniocal" run --dir "$work/run" --port /dev/null \
      --camera replay:/tmp --psi -1 1 1
    ;;
  atomic_output)  # a write that fails half way leaves the previous file whole and no temporary
    simulate
    "$goniocal" solve "$work/obs.csv" --image-size 2048x2048 --pixel-pitch-um 5.5 --focal-mm 25 \
      -o "$work/RESULT.json" > /dev/null
    cp "$work/RESULT.json" "$work/before.json"
    # The same solve again, allowed 1 KiB of file size: the new RESULT.json cannot be written whole.
    expect 9 "RESULT.json" bash -c "trap '' XFSZ; ulimit -f 1; exec \"\$0\" \"\$@\"" "$goniocal" solve "$work/obs.csv" \
      --image-size 2048x2048 --pixel-pitch-um 5.5 --focal-mm 25 -o "$work/RESULT.json"
    cmp -s "$work/RESULT.json" "$work/before.json" || fail "RESULT.json was changed by the failed write"
    if compgen -G "$work/.RESULT.json.tmp*" > /dev/null; then fail "a temporary file was left behind"; fi
    ;;
  *) fail "unknown case" ;;
esac
echo "bad_input_test ($case_name): passed"
