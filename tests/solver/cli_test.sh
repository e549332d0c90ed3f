#!/bin/sh
# Whole-program checks of `goniocal simulate | solve | compare | report`: round trip on simulated
# data, a run directory, exports read by mrcal and cv2, the full model, and bad input refused with
# the documented exit code and no RESULT.json left behind.
# usage: cli_test.sh GONIOCAL SOURCE_DIR
set -eu
G=$1
SRC=$2
PY=/usr/bin/python3
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
CAM="--image-size 2048x2048 --pixel-pitch-um 5.5 --focal-mm 25"

expect_exit() {  # expect_exit CODE COMMAND...
  want=$1
  shift
  set +e
  "$@" >"$T/out.txt" 2>&1
  got=$?
  set -e
  if [ "$got" != "$want" ]; then
    echo "FAIL: exit $got (wanted $want): $*"
    cat "$T/out.txt"
    exit 1
  fi
}

"$G" simulate -o "$T/obs.csv" --truth "$T/truth.json" --seed 3
"$G" solve "$T/obs.csv" $CAM -o "$T/result.json" --cross-validate \
  --export-opencv "$T/camera.yaml" --export-mrcal "$T/camera.cameramodel"
"$G" compare "$T/result.json" "$T/truth.json" --json >"$T/compare.json"
$PY -c "import json,sys; c=json.load(open('$T/compare.json')); sys.exit(0 if c['rms_px'] < 0.05 else 'compare: %s' % c)"
$PY -c "
import json
r = json.load(open('$T/result.json'))
for key in ['intrinsics', 'std', 'R_rc', 't_rc_mm', 'points', 'rms_px', 'n_observations', 'n_rejected', 'model', 'warnings']:
    assert key in r, key
assert r['model'] == 'paper' and r['t_rc_mm'] is None and r['n_observations'] == 625
assert sorted(r['intrinsics']) == sorted(['ax','ay','u0','v0','k1','k2','k3','p1','p2','b1','b2'])
assert len(r['cross_validation']['groups']) == 4
assert any('b1' in w for w in r['warnings'])
"
$PY "$SRC/tests/solver/check_exports.py" "$T/result.json" "$T/camera.yaml" "$T/camera.cameramodel"

"$G" report "$T/result.json" --dir "$T/report"
for f in report.md spots.png residuals_image.png residuals_table.png distortion.png uncertainty.png; do
  test -s "$T/report/$f" || { echo "FAIL: report lacks $f"; exit 1; }
done

# A run directory with observations.csv is accepted.
mkdir "$T/run"
cp "$T/obs.csv" "$T/run/observations.csv"
"$G" solve "$T/run" $CAM -o "$T/run_result.json" >/dev/null

# The full model over three distances, and its focal-vs-distance plot.
"$G" simulate -o "$T/multi.csv" --distance P1=2.5 --distance P2=3.75 --distance P3=5 --t-rc-mm 0,0,5 --seed 4
"$G" solve "$T/multi.csv" $CAM --model full --distance P1=2.5+-0.005 --distance P2=3.75+-0.005 \
  --distance P3=5+-0.005 -o "$T/full.json" >/dev/null
$PY -c "
import json
r = json.load(open('$T/full.json'))
assert abs(r['t_rc_mm'][2] - 5) < 4 * r['t_rc_std_mm'][2], r['t_rc_mm']
assert len(r['per_point_fits']) == 3
"
"$G" report "$T/full.json" --dir "$T/full_report" >/dev/null
test -s "$T/full_report/focal_vs_distance.png"

# Bad input: exit code, message naming the place, no result written.
printf 'point,psi_deg,phi_deg,u,v\nL1,0,0,nan,3\n' >"$T/bad.csv"
expect_exit 3 "$G" solve "$T/bad.csv" $CAM -o "$T/bad.json"
grep -q "bad.csv:2: field 'u' is not finite" "$T/out.txt"
test ! -e "$T/bad.json"
expect_exit 3 "$G" solve "$T/obs.csv" --image-size 1024x1024 --pixel-pitch-um 5.5 --focal-mm 25 -o "$T/bad.json"
grep -q "outside the 1024x1024 image" "$T/out.txt"
test ! -e "$T/bad.json"
expect_exit 8 "$G" solve "$T/obs.csv" $CAM --model full --distance L1=3.75+-0.01 -o "$T/bad.json"
grep -q "cannot estimate t_RC" "$T/out.txt"
test ! -e "$T/bad.json"
expect_exit 2 "$G" solve "$T/obs.csv" $CAM --distance L1=far -o "$T/bad.json"
expect_exit 2 "$G" solve "$T/obs.csv" --image-size 2048 --pixel-pitch-um 5.5 --focal-mm 25 -o "$T/bad.json"
expect_exit 3 "$G" solve "$T/missing.csv" $CAM -o "$T/bad.json"
test ! -e "$T/bad.json"
echo "cli_test: all passed"
