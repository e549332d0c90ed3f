#!/usr/bin/env bash
# The emulated rig's camera as Aravis's own tools see it (issue 16): a feature tree whose
# initial values are valid and whose every offered trigger source works, the documented
# `--no-packet-socket` for its streaming tools, no GenICam file left behind however the emulator
# ends, and a camera left as the run found it.
#   rig_camera_tools_test.sh GONIOCAL RIG_EMULATOR CASE
set -euo pipefail
goniocal="$1"; rig_emulator="$2"; case_name="$3"
work=$(mktemp -d /tmp/goniocal-camera-tools-XXXXXX)
rig_pid=""
cleanup() {
  if [[ -n "$rig_pid" ]]; then kill "$rig_pid" 2>/dev/null || true; wait "$rig_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL ($case_name): $*" >&2; exit 1; }
tmp=${TMPDIR:-/tmp}

# Starts the emulated rig; sets $pty, $camera (aravis:ID) and $device (ID).
start_rig() {
  "$rig_emulator" --speed max > "$work/rig.out" 2> "$work/rig.err" &
  rig_pid=$!
  for _ in $(seq 1800); do  # another emulated camera on this machine may hold the address first
    if grep -q '^ready' "$work/rig.out"; then
      pty=$(sed -n 's/^pty //p' "$work/rig.out"); camera=$(sed -n 's/^camera //p' "$work/rig.out")
      device=${camera#aravis:}
      return
    fi
    kill -0 "$rig_pid" 2>/dev/null || fail "the emulated rig ended: $(cat "$work/rig.err")"
    sleep 0.1
  done
  fail "the emulated rig did not become ready"
}

feature() { arv-tool-0.8 -n "$device" control "$@" 2>&1; }

case "$case_name" in
  feature_tree)  # every initial value valid, every offered trigger source one that fires
    start_rig
    out=$(feature TriggerSource)
    [[ "$out" == *"TriggerSource = Line0"* ]] || fail "TriggerSource on a fresh emulator: $out"
    # The values the tree offers: only Line0 (the one the rig's trigger output drives).
    arv-tool-0.8 -n "$device" features > "$work/features" 2>&1
    values=$(awk "/'TriggerSource'/ {s = 1; next} s && /EnumEntry/ {print; next} s {exit}" "$work/features")
    [[ -n "$values" ]] || fail "no TriggerSource entries listed: $(head -80 "$work/features")"
    if grep -q "Software" <<< "$values"; then fail "Software is offered but nothing fires it: $values"; fi
    grep -q "'Line0'" <<< "$values" || fail "Line0 not offered: $values"
    # Every feature reads back a value its tree names (none starts at a value no entry names).
    arv-tool-0.8 -n "$device" values > "$work/values" 2>&1
    grep -q "'TriggerSource' = 'Line0'" "$work/values" || fail "TriggerSource value: $(grep Trigger "$work/values")"
    if grep -q "(null)" "$work/values"; then fail "a feature reads (null): $(grep "(null)" "$work/values")"; fi
    ;;
  no_packet_socket)  # the streaming tool as the README says to run it
    start_rig
    out=$(timeout 60 arv-camera-test-0.8 -n "$device" --no-packet-socket -a --duration 3 2>&1 || true)
    grep -Eq "n_completed_buffers += [1-9]" <<< "$out" || fail "no frames with --no-packet-socket: $out"
    ;;
  genicam_file)  # the rewritten GenICam XML never outlives its emulator, however it ends
    start_rig
    xml="$tmp/goniocal-rig-camera-$rig_pid.xml"
    # The camera serves its description from memory: the file is not needed once it runs.
    arv-tool-0.8 -n "$device" genicam 2>&1 | grep -q '<EnumEntry Name="Line0"' || fail "the camera serves no GenICam XML"
    [[ ! -e "$xml" ]] || fail "$xml exists while the emulator runs"
    kill -9 "$rig_pid"; wait "$rig_pid" 2>/dev/null || true
    [[ ! -e "$xml" ]] || fail "$xml left after kill -9"
    start_rig
    xml="$tmp/goniocal-rig-camera-$rig_pid.xml"
    kill -TERM "$rig_pid"; wait "$rig_pid" 2>/dev/null || true; rig_pid=""
    [[ ! -e "$xml" ]] || fail "$xml left after SIGTERM"
    # An --inject refused after the camera exists: the emulator exits with a usage error.
    "$rig_emulator" --inject "wobble" > "$work/bad.out" 2>&1 &
    bad_pid=$!
    rc=0; wait "$bad_pid" || rc=$?
    [[ "$rc" == 2 ]] || fail "--inject wobble: exit $rc: $(cat "$work/bad.out")"
    [[ ! -e "$tmp/goniocal-rig-camera-$bad_pid.xml" ]] || fail "left after a usage error"
    ;;
  restored)  # a run leaves the camera as it found it: free-running, full frame
    start_rig
    before=$(feature TriggerMode TriggerSource Width Height OffsetX OffsetY PixelFormat)
    # Two positions are measured and then cannot determine a camera model (exit 8): enough here.
    rc=0
    "$goniocal" run --dir "$work/run" --port "$pty" --camera "$camera" --psi 0 1 1 --phi 0 0 1 --no-progress \
      > "$work/run.out" 2>&1 || rc=$?
    [[ "$rc" == 0 || "$rc" == 8 ]] || fail "the run failed (exit $rc): $(tail -20 "$work/run.out")"
    grep -q "camera: [1-9][0-9]* frames" "$work/run.out" || fail "the run took no frames: $(tail -20 "$work/run.out")"
    after=$(feature TriggerMode TriggerSource Width Height OffsetX OffsetY PixelFormat)
    [[ "$before" == "$after" ]] || fail "the camera was left changed: before: $before; after: $after"
    ;;
  *) fail "unknown case" ;;
esac
echo "rig_camera_tools_test ($case_name): passed"
