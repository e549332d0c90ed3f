#!/usr/bin/env bash
# The one emulator front: goniocal-emulator and goniocal-rig-emulator take the same options (the
# rig emulator adds its camera and scene), refuse the same bad ones, document every option in
# --help, and the rig emulator's firmware options work: on TCP alone, with a reset cause and a
# flash, its control socket serving the firmware's and the camera's commands.
#   fronts_test.sh GONIOCAL EMULATOR RIG_EMULATOR CASE
set -euo pipefail
goniocal="$1"; emulator="$2"; rig_emulator="$3"; case_name="$4"
work=$(mktemp -d /tmp/goniocal-fronts-XXXXXX)
rig_pid=""
cleanup() {
  if [[ -n "$rig_pid" ]]; then kill "$rig_pid" 2>/dev/null || true; wait "$rig_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

fail() { echo "FAIL ($case_name): $*" >&2; exit 1; }

# expect CODE PATTERN COMMAND...: the exit code, and stdout+stderr matching the extended regex.
expect() {
  local want="$1" pattern="$2"; shift 2
  local rc=0
  timeout 20 "$@" > "$work/out" 2>&1 < /dev/null || rc=$?
  [[ "$rc" == "$want" ]] || fail "exit $rc, wanted $want: $*: $(head -c 2000 "$work/out")"
  grep -Eq -- "$pattern" "$work/out" || fail "no /$pattern/ in the output of $*: $(head -c 2000 "$work/out")"
}

control() {  # control SOCKET COMMAND: the reply line
  /usr/bin/python3 - "$1" "$2" <<'PY'
import socket, sys
with socket.socket(socket.AF_UNIX) as s:
    s.connect(sys.argv[1])
    s.sendall((sys.argv[2] + "\n").encode())
    print(s.makefile().readline().strip())
PY
}

firmware_options=(--plant --no-pty --tcp --control --ground-truth --speed --reset-cause --seed --inject --inject-at
                  --inject-after --flash --boot-rom)
rig_options=(--scene --truth-out --camera-drop --camera-serial)

case "$case_name" in
  options)
    for program in "$emulator" "$rig_emulator"; do
      expect 0 "^usage: " "$program" --help
      for flag in "${firmware_options[@]}"; do
        grep -Eq -- "^  $flag( |,|$)" "$work/out" || fail "$program --help does not document $flag"
      done
      grep -q "^  -h, --help" "$work/out" || fail "$program --help does not document --help"
      grep -q '^examples:' "$work/out" || fail "$program --help gives no example"
      grep -q 'link-duplicate P' "$work/out" || fail "$program --help lists no control commands"
      expect 2 "--speed must be positive or 'max', got '-1'" "$program" --speed -1
      expect 2 "--reset-cause: unknown cause 'sometimes'" "$program" --reset-cause sometimes
      expect 2 "nothing to talk to" "$program" --no-pty
      expect 2 "--tcp needs a port 0..65535" "$program" --tcp 70000
      expect 2 "--boot-rom needs --flash" "$program" --boot-rom
      expect 2 "unknown argument '--bogus'" "$program" --bogus
    done
    expect 0 "^usage: " "$rig_emulator" --help
    for flag in "${rig_options[@]}"; do
      grep -Eq -- "^  $flag " "$work/out" || fail "goniocal-rig-emulator --help does not document $flag"
    done
    grep -q 'camera-vanish' "$work/out" || fail "goniocal-rig-emulator --help lists no camera commands"
    expect 2 "--scene" "$emulator" --scene x.json  # the camera's options are the rig emulator's alone
    expect 2 "--camera-drop needs a probability 0..1" "$rig_emulator" --camera-drop 1.5
    ;;
  rig_on_tcp)
    # Another emulated rig on this machine may hold the camera's address: the rig waits for it.
    "$rig_emulator" --no-pty --tcp 0 --reset-cause watchdog --speed max --flash "$work/chip.bin" \
      --control "$work/control" > "$work/rig.out" 2> "$work/rig.err" &
    rig_pid=$!
    for _ in $(seq 18000); do
      grep -q '^ready' "$work/rig.out" && break
      kill -0 "$rig_pid" 2>/dev/null || break
      sleep 0.05
    done
    grep -q '^ready' "$work/rig.out" || fail "the rig emulator did not start: $(cat "$work/rig.out" "$work/rig.err")"
    ! grep -q '^pty ' "$work/rig.out" || fail "--no-pty opened a pty"
    grep -q '^camera aravis:' "$work/rig.out" || fail "no camera line"
    tcp=$(sed -n 's/^tcp //p' "$work/rig.out")
    [[ -n "$tcp" ]] || fail "no tcp line: $(cat "$work/rig.out")"
    # The firmware booted from a watchdog reset: the host sees that fault (exit 7).
    expect 7 "watchdog reset" "$goniocal" rig status --port "tcp://$tcp" --json
    # One control socket serves the camera's commands and the firmware's, --flash's among them.
    [[ $(control "$work/control" camera-status) == "ok triggers 0 "* ]] || fail "camera-status"
    [[ $(control "$work/control" status) == "ok {"* ]] || fail "status"
    [[ $(control "$work/control" "reset bootloader") == ok ]] || fail "reset bootloader (needs --flash)"
    [[ $(control "$work/control" wobble) == *"led ID|off"* ]] || fail "an unknown command's error lists the camera's"
    ;;
  *) fail "unknown case" ;;
esac
echo "PASS ($case_name)"
