#!/usr/bin/env bash
# Run by tools/package-test inside the Debian 12 root where the packages were just installed, in a
# network namespace of its own: everything here uses the installed files only.
#   package-test-checks.sh VERSION
set -euo pipefail
version="$1"
work=$(mktemp -d /tmp/checks-XXXXXX)
cd "$work"
rig_pid=""
cleanup() {
  if [[ -n "$rig_pid" ]]; then kill "$rig_pid" 2>/dev/null || true; wait "$rig_pid" 2>/dev/null || true; fi
}
trap cleanup EXIT
check() { echo "package-test: $*"; }
fail() { echo "package-test: FAIL: $*" >&2; exit 1; }
ip link set lo up

# The programs and their pages, where the package put them.
[[ "$(command -v goniocal)" == /usr/bin/goniocal ]] || fail "goniocal is not /usr/bin/goniocal"
[[ "$(goniocal --version)" == "$version" ]] || fail "goniocal --version says '$(goniocal --version)'"
check "goniocal --version: $version"
MANPAGER=cat MANWIDTH=120 man goniocal-solve > man.txt 2>&1 || fail "man goniocal-solve: $(cat man.txt)"
grep -q -- "--pixel-pitch-um" man.txt && grep -q "^EXAMPLES" man.txt || fail "man goniocal-solve: $(head -20 man.txt)"
for page in goniocal goniocal-run goniocal-rig-info goniocal-flash goniocal-emulator goniocal-rig-emulator; do
  man -w "$page" > /dev/null || fail "no manual page $page"
done
check "man goniocal-solve (and goniocal, -run, -rig-info, -flash, -emulator, -rig-emulator)"
[[ -f /usr/share/bash-completion/completions/goniocal ]] && bash -n /usr/share/bash-completion/completions/goniocal \
  || fail "the bash completion"

# Simulate and solve.
goniocal simulate -o obs.csv --truth truth.json > simulate.log 2>&1 || fail "goniocal simulate: $(cat simulate.log)"
goniocal solve obs.csv --image-size 2048x2048 --pixel-pitch-um 5.5 --focal-mm 25 -o RESULT.json > solve.log 2>&1 \
  || fail "goniocal solve: $(cat solve.log)"
goniocal compare RESULT.json truth.json > compare.log 2>&1 || fail "goniocal compare: $(cat compare.log)"
check "goniocal simulate + solve ($(grep -m1 -i rms solve.log || true))"

# The packaged firmware, found without a path.
goniocal flash --dry-run --json > flash.json 2> flash.err || fail "goniocal flash --dry-run: $(cat flash.err)"
python3 - "$version" <<'PY' || fail "goniocal flash --dry-run: $(cat flash.json)"
import json, sys
out = json.load(open("flash.json"))
assert out["image"] == "/usr/share/goniocal/firmware/goniocal-fw-stm32f4.elf", out
assert out["image_firmware_version"] == sys.argv[1] and out["image_board"] == "goniocal-f405", out
record = json.load(open("/usr/share/goniocal/firmware/goniocal-fw-stm32f4.json"))
assert record["build_id"] == out["image_build_id"], (record, out)
PY
check "goniocal flash --dry-run: $(goniocal flash --dry-run 2>&1)"

# The udev rule: read without complaint, and on a device with the rig bridge's properties it
# names the link and sets group and mode.
rule=/lib/udev/rules.d/60-goniocal-rig.rules
[[ -f "$rule" ]] || fail "no $rule"
udevadm test --action=add /sys/class/tty/tty0 > udev.log 2>&1 || true
grep -q "60-goniocal-rig.rules" udev.log || fail "udevadm test did not read the rule: $(head -20 udev.log)"
if grep "60-goniocal-rig.rules" udev.log | grep -Eiq "invalid|unknown|error|fail|ignor"; then
  fail "udevadm test complains about the rule: $(grep 60-goniocal-rig.rules udev.log)"
fi
# The same rule, with the properties udev's usb_id gives an FT230X bridge (serial FT5XYZ):
mkdir -p /etc/udev/rules.d
sed 's/^SUBSYSTEMS=="usb", ENV{ID_VENDOR_ID}=="", IMPORT{builtin}="usb_id"$/ENV{ID_VENDOR_ID}="0403", ENV{ID_MODEL_ID}="6015", ENV{ID_SERIAL_SHORT}="FT5XYZ"/' \
  "$rule" > /etc/udev/rules.d/60-goniocal-rig.rules
grep -q 'ENV{ID_SERIAL_SHORT}="FT5XYZ"' /etc/udev/rules.d/60-goniocal-rig.rules || fail "the rule's usb_id line changed"
udevadm test --action=add /sys/class/tty/tty0 > udev-rig.log 2>&1 || true
rm /etc/udev/rules.d/60-goniocal-rig.rules
grep -q "^DEVLINKS=.*/dev/goniocal-rig-FT5XYZ" udev-rig.log && grep -q "^DEVLINKS=.*/dev/goniocal-rig\( \|$\)" udev-rig.log \
  || fail "udevadm test: no /dev/goniocal-rig-FT5XYZ and /dev/goniocal-rig: $(grep -E 'DEVLINKS|goniocal' udev-rig.log)"
plugdev=$(getent group plugdev | cut -d: -f3)
grep -Eq "60-goniocal-rig.rules:[0-9]+ GROUP $plugdev\$" udev-rig.log && grep -Eq "60-goniocal-rig.rules:[0-9]+ MODE 0660\$" udev-rig.log \
  || fail "udevadm test: not group plugdev ($plugdev), mode 0660: $(grep -E 'GROUP|MODE' udev-rig.log)"
check "udevadm test: the rule reads cleanly; a FT230X bridge gets $(grep '^DEVLINKS=' udev-rig.log | sed 's/^DEVLINKS=//'), group plugdev"

# The units: systemd-analyze verify on an instance of each.
mkdir -p units/system units/user
cp /lib/systemd/system/goniocal-run@.service "units/system/goniocal-run@srv-goniocal-night1.service"
cp /usr/lib/systemd/user/goniocal-run@.service "units/user/goniocal-run@home-lab-night1.service"
mkdir -p /srv/goniocal/night1 /home/lab/night1
systemd-analyze verify "units/system/goniocal-run@srv-goniocal-night1.service" > verify-system.log 2>&1 \
  || fail "systemd-analyze verify (system unit): $(cat verify-system.log)"
[[ ! -s verify-system.log ]] || fail "systemd-analyze verify (system unit) says: $(cat verify-system.log)"
systemd-analyze verify "units/user/goniocal-run@home-lab-night1.service" > verify-user.log 2>&1 \
  || fail "systemd-analyze verify (user unit): $(cat verify-user.log)"
[[ ! -s verify-user.log ]] || fail "systemd-analyze verify (user unit) says: $(cat verify-user.log)"
check "systemd-analyze verify: goniocal-run@.service (system and user) clean"
# The emulated rig, and a short run against it.
goniocal-rig-emulator --truth-out rig-truth.json --control control > rig.out 2> rig.err &
rig_pid=$!
for _ in $(seq 1200); do
  grep -q '^ready' rig.out && break
  kill -0 "$rig_pid" 2>/dev/null || break
  sleep 0.05
done
grep -q '^ready' rig.out || fail "the emulated rig did not come up: $(cat rig.out rig.err)"
pty=$(sed -n 's/^pty //p' rig.out)
camera=$(sed -n 's/^camera //p' rig.out)
goniocal rig info --port "$pty" > info.txt 2>&1 || fail "goniocal rig info: $(cat info.txt)"
grep -q "firmware          $version" info.txt || fail "rig info: $(cat info.txt)"
grid=(--psi -10 10 5 --phi -10 10 5)
goniocal run --dir run1 --port "$pty" --camera "$camera" --truth rig-truth.json "${grid[@]}" --no-progress > run1.log 2>&1 \
  || fail "goniocal run: $(tail -20 run1.log)"
[[ -f run1/RESULT.json ]] || fail "the run wrote no RESULT.json: $(tail -5 run1.log)"
check "the emulated rig (rig info, $camera) and a short run: $(grep '^run:' run1.log)"

# --port auto: the one rig that a /dev/goniocal-rig-SERIAL link (the udev rule's) points at.
ln -s "$pty" /dev/goniocal-rig-EMULATED
goniocal ports --json > ports.json 2> ports.err || fail "goniocal ports: $(cat ports.err)"
python3 - "$pty" <<'PY' || fail "goniocal ports --json does not mark the rig: $(cat ports.json)"
import json, os, sys
ports = json.load(open("ports.json"))
rigs = [p for p in ports if p["rig"]]
assert len(rigs) == 1 and rigs[0]["rig_link"] == "/dev/goniocal-rig-EMULATED", ports
assert os.path.realpath(rigs[0]["name"]) == os.path.realpath(sys.argv[1]), ports
PY
goniocal ports | grep -q "\[rig: /dev/goniocal-rig-EMULATED\]" || fail "goniocal ports: $(goniocal ports)"
goniocal run --dir run2 --port auto --camera "$camera" "${grid[@]}" --no-progress > run2.log 2>&1 \
  || fail "goniocal run --port auto: $(tail -20 run2.log)"
grep -q '/dev/goniocal-rig-EMULATED' run2/rig.json || fail "run --port auto did not take the rig's link: $(cat run2/rig.json)"
check "goniocal ports marks it, goniocal run --port auto took /dev/goniocal-rig-EMULATED"
ln -s /dev/zero /dev/goniocal-rig-SECOND  # another device behind a second link
rc=0; goniocal run --dir run3 --port auto --camera "$camera" "${grid[@]}" > auto2.log 2>&1 || rc=$?
[[ $rc == 2 ]] && grep -q "goniocal-rig-EMULATED" auto2.log && grep -q "goniocal-rig-SECOND" auto2.log \
  || fail "--port auto with two rigs: exit $rc, wanted 2 and both named: $(cat auto2.log)"
rm /dev/goniocal-rig-SECOND
check "goniocal run --port auto with two rigs: $(grep error auto2.log)"

# systemctl stop sends SIGTERM: the position in hand is finished and journaled, the session
# recorded, exit 130; --resume then completes the run with every position once.
goniocal run --dir run4 --port "$pty" --camera "$camera" --psi -10 10 2 --phi -10 10 2 --no-progress > run4.log 2>&1 &
run_pid=$!
for _ in $(seq 1200); do
  [[ -f run4/journal ]] && (($(grep -c '"psi_deg"' run4/journal || true) >= 5)) && break
  kill -0 "$run_pid" 2>/dev/null || break
  sleep 0.05
done
kill -TERM "$run_pid"
rc=0; wait "$run_pid" || rc=$?
[[ $rc == 130 ]] || fail "goniocal run after SIGTERM: exit $rc, wanted 130: $(tail -5 run4.log)"
grep -q "SIGTERM" run4/journal || fail "the journal does not record the stop: $(tail -3 run4/journal)"
python3 - <<'PY' || fail "run_stats.json after SIGTERM: $(cat run4/run_stats.json)"
import json
sessions = json.load(open("run4/run_stats.json"))["sessions"]
assert sessions[-1]["ended"] == "interrupted", sessions[-1]
PY
kept=$(grep -c '"psi_deg"' run4/journal)
goniocal run --resume run4 --port "$pty" --camera "$camera" --no-progress > run4-resume.log 2>&1 \
  || fail "goniocal run --resume after SIGTERM: $(tail -10 run4-resume.log)"
grep -q "$kept kept from the journal" run4-resume.log || fail "resume: $(grep '^run:' run4-resume.log)"
check "SIGTERM: exit 130 with $kept positions journaled, resumed: $(grep '^run:' run4-resume.log)"

echo "package-test: all checks passed"
