#!/usr/bin/env bash
# Whole-program tests of `goniocal ports` and `goniocal rig info` against the loop-back peer on a
# real pty: usage: rig_cli_test.sh GONIOCAL PEER SHIM CASE
# (SHIM: tests/cli/serialport_shim.c built as a shared object, for the serial_port_* cases)
set -euo pipefail
goniocal="$1"; peer="$2"; shim="$3"; case_name="$4"
work=$(mktemp -d)
peer_pid=""
holder_pid=""
stop() {  # stop PID: ends a process this script started
  kill "$1" 2>/dev/null || true
  wait "$1" 2>/dev/null || true
}
cleanup() {
  if [[ -n "$peer_pid" ]]; then stop "$peer_pid"; fi
  if [[ -n "$holder_pid" ]]; then stop "$holder_pid"; fi
  rm -rf "$work"
}
trap cleanup EXIT

# shellcheck source=tests/cli/lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"  # fail, expect

# start_peer ARGS...: starts the peer, sets $pty to its pseudo-terminal (or tcp://ADDRESS).
start_peer() {
  "$peer" "$@" > "$work/peer.out" 2>&1 &
  peer_pid=$!
  for _ in $(seq 100); do
    if grep -q '^PTY ' "$work/peer.out"; then pty=$(sed -n 's/^PTY //p' "$work/peer.out" | head -1); return; fi
    if grep -q '^TCP ' "$work/peer.out"; then pty=tcp://$(sed -n 's/^TCP //p' "$work/peer.out" | head -1); return; fi
    sleep 0.05
  done
  fail "the peer did not announce a pty: $(cat "$work/peer.out")"
}

json_field() {  # json_field FILE PYTHON-EXPRESSION-ON-d
  /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print($2)" "$1"
}

case "$case_name" in
  ports)
    expect 0 '' "$goniocal" ports
    expect 0 '^\[' "$goniocal" ports --json
    json_field "$work/out" "all('name' in p and 'usb_vid' in p for p in d)" | grep -q True || fail "ports --json lacks fields"
    expect 0 'List serial ports' "$goniocal" ports --help
    ;;
  info)
    start_peer
    expect 0 'board +loopback-peer' "$goniocal" rig info --port "$pty"
    expect 0 'protocol +1\.1' "$goniocal" rig info --port "$pty"
    expect 0 '"board": "loopback-peer"' "$goniocal" rig info --port "$pty" --json
    [[ $(json_field "$work/out" "d['identity']['axes'][0]['counts_per_rev']") == 1048576 ]] || fail "counts_per_rev"
    [[ $(json_field "$work/out" "d['identity']['message_table_matches']") == True ]] || fail "message table hash"
    [[ $(json_field "$work/out" "d['status']['state']") == unhomed ]] || fail "state"
    ;;
  info_via_symlink_lossy)
    start_peer --link "$work/rig" --drop 0.005 --corrupt 0.003 --seed 5
    expect 0 '"board": "loopback-peer"' "$goniocal" rig info --port "$work/rig" --json
    ;;
  info_tcp)
    start_peer --tcp 0 --drop 0.005 --corrupt 0.003 --seed 9
    expect 0 '"board": "loopback-peer"' "$goniocal" rig info --port "$pty" --json
    expect 0 'board +loopback-peer' "$goniocal" rig info --port "$pty"
    ;;
  move_not_homed)
    # Refused because the table is not homed: a rig condition (exit 7), and what to do about it.
    start_peer
    expect 7 "refused MOVE: not homed.*home first \(goniocal rig home --port $pty\)" "$goniocal" rig move --port "$pty" --psi 1
    ;;
  usage)
    expect 0 'info' "$goniocal" rig --help
    expect 0 '--port' "$goniocal" rig info --help
    expect 2 'port' "$goniocal" rig info
    expect 2 '' "$goniocal" rig
    expect 2 'parity' "$goniocal" rig info --port /dev/null --parity mark
    expect 2 'tcp://HOST:PORT' "$goniocal" rig info --port tcp://nohost
    ;;
  unknown_port)
    expect 4 '/dev/goniocal-no-such-port does not exist' "$goniocal" rig info --port /dev/goniocal-no-such-port
    expect 4 'nothing listens at tcp://127\.0\.0\.1:1' "$goniocal" rig info --port tcp://127.0.0.1:1
    ;;
  port_in_use)
    start_peer
    # Another program holds the port: a subshell that locks it and becomes `sleep`.
    ( exec 9<>"$pty"; flock --nonblock 9; exec sleep 30 ) &
    holder_pid=$!
    sleep 0.2
    expect 4 'in use by another program' "$goniocal" rig info --port "$pty"
    ;;
  run_devices_first)  # goniocal run checks the rig and the camera before it creates anything
    expect 4 'does not exist' "$goniocal" run --dir "$work/run" --port /dev/goniocal-no-such-port \
      --camera replay:/tmp --psi -1 1 1 --phi -1 1 1 --no-progress
    [[ ! -e "$work/run" ]] || fail "a wrong --port left a run directory behind"
    start_peer
    expect 4 'replay camera' "$goniocal" run --dir "$work/run" --port "$pty" \
      --camera "replay:$work/no-such-frames" --psi -1 1 1 --phi -1 1 1 --no-progress
    [[ ! -e "$work/run" ]] || fail "a wrong --camera left a run directory behind"
    ;;
  garbage)
    start_peer --garbage
    expect 5 'answers garbage' "$goniocal" rig info --port "$pty"
    ;;
  silent)
    start_peer --silent
    expect 5 'no answer from the rig' "$goniocal" rig info --port "$pty"
    ;;
  incompatible)
    start_peer --protocol-major 2
    expect 6 'speaks protocol version 2\.1, this host speaks 1\.1' "$goniocal" rig info --port "$pty"
    stop "$peer_pid"; peer_pid=""
    start_peer --header-version 7
    expect 6 'protocol version 7' "$goniocal" rig info --port "$pty" --json
    ;;
  serial_port_lossy)
    # The libserialport path real ports take, on a pty through the shim, over a lossy line
    # (rates such that a 112-byte IDENTIFY reply still gets through in about 1 of 2 tries).
    start_peer --drop 0.005 --corrupt 0.003 --seed 3
    expect 0 '"board": "loopback-peer"' env GONIOCAL_SHIM_PORT=/dev/ttyGONIOCAL0 GONIOCAL_SHIM_TARGET="$pty" \
      LD_PRELOAD="$shim" ASAN_OPTIONS=verify_asan_link_order=0 \
      "$goniocal" rig info --port serial:/dev/ttyGONIOCAL0 --baud 57600 --flow rtscts --json
    ;;
  serial_port_parity_on_pty)
    # ptys silently clear PARENB; libserialport notices and the error names the setting.
    start_peer
    expect 4 'cannot set parity on /dev/ttyGONIOCAL0' env GONIOCAL_SHIM_PORT=/dev/ttyGONIOCAL0 \
      GONIOCAL_SHIM_TARGET="$pty" LD_PRELOAD="$shim" ASAN_OPTIONS=verify_asan_link_order=0 \
      "$goniocal" rig info --port serial:/dev/ttyGONIOCAL0 --parity even
    ;;
  *) fail "unknown case" ;;
esac
echo "ok: $case_name"
