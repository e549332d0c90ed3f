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
# Observations over the middle of the image only (+-4 degrees: about 640 px of 2048): the mrcal
# export's region of validity says so, and the export warns that the polynomial is extrapolated.
"$G" simulate -o "$T/centre.csv" --grid -4:4:0.5 --seed 5 -q
"$G" solve "$T/centre.csv" $CAM -o "$T/centre.json" --export-opencv "$T/centre.yaml" \
  --export-mrcal "$T/centre.cameramodel" >"$T/centre.txt" 2>&1
grep -q "warning: export: .*the observations cover [0-9]* % of the image.*extrapolated" "$T/centre.txt" ||
  { echo "FAIL: no extrapolation warning"; cat "$T/centre.txt"; exit 1; }
$PY "$SRC/tests/solver/check_exports.py" "$T/centre.json" "$T/centre.yaml" "$T/centre.cameramodel" --extrapolated

# Traceable: the maker, the command and the input's SHA-256 as sha256sum computes it.
SUM=$(sha256sum "$T/obs.csv" | cut -d' ' -f1)
$PY -c "
import json, re
r = json.load(open('$T/result.json'))
assert r['format'] == 'goniocal-result' and r['format_version'] == 1, r['format']
assert re.fullmatch('[0-9a-f]{40}(-dirty)?|unknown', r['goniocal_version']['git_commit']), r['goniocal_version']
assert re.fullmatch(r'\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ', r['created_utc']), r['created_utc']
assert r['command_line'][1:3] == ['solve', '$T/obs.csv'], r['command_line']
assert r['inputs'] == [{'role': 'observations', 'path': '$T/obs.csv', 'sha256': '$SUM', 'bytes': $(wc -c <"$T/obs.csv")}], r['inputs']
assert r['status'] == 'ok' and r['failure'] == []
"

"$G" report "$T/result.json" --dir "$T/report"
for f in report.md spots.png residuals_image.png residuals_table.png distortion.png uncertainty.png projection_uncertainty.png; do
  test -s "$T/report/$f" || { echo "FAIL: report lacks $f"; exit 1; }
done
grep -q "^Projection uncertainty (1 sigma, worst direction; projection_uncertainty.png): [0-9.e+-]* px at the principal point" \
  "$T/report/report.md" || { echo "FAIL: report.md does not quote the projection uncertainty"; exit 1; }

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

# A run directory: the camera and the distances come from its plan.json, flags override them.
mkdir "$T/run3"
cp "$T/multi.csv" "$T/run3/observations.csv"
cat >"$T/run3/plan.json" <<'PLAN'
{"image_width": 2048, "image_height": 2048, "pixel_pitch_um": 5.5, "focal_mm": 25,
 "passes": [{"point": "P1", "distance_m": 2.5, "distance_sigma_m": 0.005},
            {"point": "P2", "distance_m": 3.75, "distance_sigma_m": 0.005},
            {"point": "P3", "distance_m": 5.0, "distance_sigma_m": 0.005}]}
PLAN
"$G" solve "$T/run3" -o "$T/run3.json" >/dev/null
$PY -c "
import json
r = json.load(open('$T/run3.json'))
assert r['model'] == 'full' and r['camera'] == {'width': 2048, 'height': 2048, 'pixel_pitch_um': 5.5, 'focal_mm': 25}, r['camera']
assert abs(r['t_rc_mm'][2] - 5) < 4 * r['t_rc_std_mm'][2], r['t_rc_mm']
assert [i['role'] for i in r['inputs']] == ['observations', 'plan'], r['inputs']
"
"$G" solve "$T/run3" --model paper -o "$T/run3_paper.json" >/dev/null
$PY -c "import json; assert json.load(open('$T/run3_paper.json'))['model'] == 'paper'"
expect_exit 8 "$G" solve "$T/run3" --focal-mm 35 -o "$T/run3_35.json"
grep -q "35 mm lens" "$T/out.txt"
expect_exit 2 "$G" solve "$T/obs.csv" -o "$T/bad.json"
grep -q -- "--image-size is required (or a run directory whose plan.json gives it)" "$T/out.txt"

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
# Swapped psi/phi columns (an easy mistake) do not fit: a failed calibration, exit 8, saying why and
# what to check, and no RESULT.json unless --keep-failed asks for one (then marked failed).
awk -F, 'NR == 1 { print; next } { print $1 "," $3 "," $2 "," $4 "," $5 }' "$T/obs.csv" >"$T/swapped.csv"
expect_exit 8 "$G" solve "$T/swapped.csv" $CAM -o "$T/swapped.json" --export-opencv "$T/swapped.yaml"
grep -q "the calibration failed: residual RMS .* is above 2 px" "$T/out.txt" || { cat "$T/out.txt"; exit 1; }
grep -q "column order (point,psi_deg,phi_deg,u,v" "$T/out.txt"
test ! -e "$T/swapped.json"
test ! -e "$T/swapped.yaml"
expect_exit 8 "$G" solve "$T/swapped.csv" $CAM -o "$T/swapped.json" --keep-failed
$PY -c "
import json
r = json.load(open('$T/swapped.json'))
assert r['status'] == 'failed' and any('residual RMS' in f for f in r['failure']), r['failure']
"

# Two mounts of the camera (0 and 90 degrees) on a table 10 arcsec off perpendicular: the mount
# column, the non-orthogonality estimated; from one mount it is refused when asked for (exit 8).
"$G" simulate -o "$T/mounts.csv" --truth "$T/mounts_truth.json" --grid -12:12:3 --mounts 0,90 \
  --nonorthogonality-arcsec 10 --seed 5 >/dev/null
head -1 "$T/mounts.csv" | grep -q '^mount,point,psi_deg,phi_deg,u,v$'
"$G" solve "$T/mounts.csv" $CAM -o "$T/mounts.json" >/dev/null
$PY -c "
import json
r = json.load(open('$T/mounts.json'))
t = json.load(open('$T/mounts_truth.json'))
assert r['n_mounts'] == 2 and [m['mount'] for m in r['mounts']] == [0, 1], r['n_mounts']
assert t['table']['nonorthogonality_arcsec'] == 10, t['table']
d, s = r['table']['nonorthogonality_arcsec'], r['table_std']['nonorthogonality_arcsec']
assert abs(d - 10) < 4 * s, (d, s)
"
"$G" simulate -o "$T/one_mount.csv" --grid -12:12:3 --nonorthogonality-arcsec 10 --seed 5 >/dev/null
expect_exit 8 "$G" solve "$T/one_mount.csv" $CAM --table-errors nonorthogonality -o "$T/bad.json"
grep -q "cannot separate the table's non-orthogonality from the camera's b2" "$T/out.txt"
test ! -e "$T/bad.json"
expect_exit 2 "$G" solve "$T/one_mount.csv" $CAM --table-errors wobble -o "$T/bad.json"
grep -q "'wobble' is not one of nonorthogonality, encoder-scale" "$T/out.txt"

# Calibrations of different image sizes are not compared pixel for pixel unless told to rescale.
"$G" simulate -o "$T/small.csv" --truth "$T/small.json" --image-size 640x480 --focal-mm 8 --grid -6:6:2 >/dev/null
expect_exit 3 "$G" compare "$T/small.json" "$T/truth.json"
grep -q "small.json is a calibration of a 640x480 image, .*truth.json of a 2048x2048 image" "$T/out.txt"
"$G" compare "$T/small.json" "$T/truth.json" --rescale --json >"$T/rescaled.json"
echo "cli_test: all passed"
