#!/usr/bin/python3
"""Writes the seed corpora of the fuzz targets into tests/fuzz/corpus/<target>/ (small, real
examples). Run with /usr/bin/python3 (it needs python3-opencv for the image files); the
observations CSV and RESULT.json seeds come from `goniocal simulate` and `goniocal solve`:
    tests/fuzz/make_seeds.py build/host/host/cli/goniocal
"""
import math
import os
import random
import struct
import subprocess
import sys
import tempfile
import zlib

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def put(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


# ---- firmware_dispatch: records (see firmware_dispatch_fuzz.c) ----------------------------------
IDENTIFY, STATUS, CFG_GET, CFG_SET, HOME, MOVE, STOP, TRIGGER, CLEAR, HEARTBEAT, BOOT = range(11)


def cmd(k, payload=b""):
    return bytes([k, len(payload)]) + payload


def run(ms):
    return bytes([0x40, min(ms, 256) - 1])


def move(mask, mode, flags, psi, phi):
    return cmd(MOVE, struct.pack("<BBBii", mask, mode, flags, psi, phi))


home_both = cmd(HOME, b"\x03") + run(256) * 9
put("firmware_dispatch", "identify_status", cmd(IDENTIFY) + cmd(STATUS))
put("firmware_dispatch", "home_move_trigger",
    home_both + cmd(STATUS) + move(3, 0, 1, 2000, -1500) + run(256) * 2 + cmd(STATUS) +
    cmd(TRIGGER) + run(50) + move(1, 1, 0, -500, 0) + run(20) + cmd(STOP) + run(100))
put("firmware_dispatch", "soft_limits",
    cmd(CFG_SET, struct.pack("<Hi", 0x0140, 5000)) + cmd(CFG_GET, struct.pack("<H", 0x0140)) +
    home_both + move(1, 0, 0, 6000, 0) + move(1, 0, 0, 4000, 0) + run(200) +
    cmd(CFG_SET, struct.pack("<Hi", 0x0131, -100)) + move(2, 1, 0, 0, -200))
put("firmware_dispatch", "estop_clear",
    home_both + move(3, 0, 0, 30000, 30000) + run(5) + b"\x60" + run(10) + cmd(CLEAR) + b"\x60" +
    cmd(CLEAR) + cmd(STATUS) + b"\x71" + cmd(HOME, b"\x02") + run(30) + b"\x71" + cmd(CLEAR))
put("firmware_dispatch", "raw_types",
    bytes([0x80, 0x42, 4]) + b"\x01\x02\x03\x04" + bytes([0x80, 0x33, 0]) + bytes([0x80, 0x92, 1, 0]) +
    cmd(HEARTBEAT, struct.pack("<I", 77)) + cmd(BOOT, struct.pack("<I", 0xB007B007)) +
    cmd(CFG_SET, struct.pack("<Hi", 0x0001, 2)) + cmd(CFG_SET, struct.pack("<Hi", 0x8000 | 3 << 4, 1)))

# ---- plan -------------------------------------------------------------------------------------
put("plan", "published.json", '{"psi": {"from_deg": -12, "to_deg": 12, "step_deg": 1}, '
    '"phi": {"from_deg": -12, "to_deg": 12, "step_deg": 1}}\n')
put("plan", "two_leds.json", """{
  "psi": {"from_deg": -3, "to_deg": 3, "step_deg": 1.5},
  "phi": {"from_deg": -2, "to_deg": 2, "step_deg": 0.5},
  "serpentine": false,
  "passes": [{"point": "near", "distance_m": 2.5, "distance_sigma_m": 0.002, "prompt": "switch on the near LED"},
             {"point": "far", "distance_m": 5.0}],
  "exposures_per_position": 3, "revisit_zero_every": 10, "correct_drift": true, "keep_frames": true,
  "exposure_us": 1500, "peak_target": 0.5, "image_width": 640, "image_height": 480,
  "pixel_pitch_um": 4.8, "focal_mm": 12
}
""")

# ---- journal: byte 0 mode (bit 0: add checksums, bit 1: cut by byte 1), then the text ------------
def record(fields):
    import json
    return json.dumps(fields, separators=(",", ":"), sort_keys=True)


def line(body):
    return "%s *%08x\n" % (body, zlib.crc32(body.encode()) & 0xffffffff)


def position(index, psi, phi):
    return record({"type": "position", "index": index, "pass": 0, "point": "0", "kind": "grid",
                   "commanded_psi_deg": psi, "commanded_phi_deg": phi,
                   "latched_psi_counts": int(psi / 360 * 8388608), "latched_phi_counts": int(phi / 360 * 8388608),
                   "psi_deg": psi, "phi_deg": phi, "trigger_count": index + 1, "mcu_ticks": 1000000 * index,
                   "frame_id": 65400 + index, "camera_timestamp_ns": 10 ** 9 * index, "host_timestamp_ns": 10 ** 9 * index,
                   "settle_ms": 61.5, "exposure_us": 2000.0, "exposures": 1, "u": 1023.5 + psi * 80, "v": 1023.5 + phi * 80,
                   "sigma_u": 0.0, "sigma_v": 0.0, "peak": 150.0, "snr": 300.0, "size": 1.6, "spot_flags": 0})


note = record({"type": "note", "kind": "resume", "message": "resumed after 2 positions", "host_timestamp_ns": 5})
journal = line(position(0, -1.0, -1.0)) + line(position(1, -1.0, 0.0)) + line(note) + line(position(2, 0.0, 0.0))
put("journal", "clean", b"\x00\x00" + journal.encode())
put("journal", "torn", b"\x02\x11" + journal.encode())
bodies = position(0, 0.5, 0.5) + "\n" + note + "\n" + position(1, 0.5, 1.0) + "\n"
put("journal", "records_checksummed_here", b"\x01\x00" + bodies.encode())

# ---- spot: width-1, height-1, mode, predicted u, v, then pixels ---------------------------------
rng = random.Random(1)
def spot_image(w, h, cu, cv_, sigma, amp, bg, deep):
    out = bytearray()
    for y in range(h):
        for x in range(w):
            value = bg + amp * math.exp(-((x - cu) ** 2 + (y - cv_) ** 2) / (2 * sigma * sigma)) + rng.gauss(0, 1.5)
            value = max(0, int(round(value)))
            out += struct.pack("<H", min(value, 65535)) if deep else bytes([min(value, 255)])
    return bytes(out)


put("spot", "gauss_8bit", bytes([31, 31, 0x04, 0, 0]) + spot_image(32, 32, 15.3, 16.7, 1.8, 180, 12, False))
put("spot", "centroid_16bit_roi", bytes([39, 29, 0x01 | 0x08, 20, 14]) + spot_image(40, 30, 20.6, 14.2, 2.5, 3000, 200, True))
put("spot", "saturated_edge", bytes([23, 23, 0x02 | 0x10, 0, 0]) + spot_image(24, 24, 1.0, 12.0, 2.0, 2000, 30, True))

# ---- chessboard: width-8, height-8, mode (bit 0 plain), scale-1, then pixels ---------------------
def plain_board(cols, rows, square, margin):
    w, h = (cols + 1) * square + 2 * margin, (rows + 1) * square + 2 * margin
    img = np.full((h, w), 230, np.uint8)
    for r in range(rows + 1):
        for c in range(cols + 1):
            if (r + c) % 2 == 0:
                y, x = margin + r * square, margin + c * square
                img[y:y + square, x:x + square] = 25
    return img


board = plain_board(4, 3, 10, 8)
put("chessboard", "plain_4x3", bytes([board.shape[1] - 8, board.shape[0] - 8, 0x01, 0]) + board.tobytes())
put("chessboard", "plain_4x3_forstner_x2", bytes([board.shape[1] - 8, board.shape[0] - 8, 0x03, 1]) + board.tobytes())
noise = np.random.default_rng(2).integers(0, 256, (40, 40), dtype=np.uint8)
put("chessboard", "noise_improved", bytes([32, 32, 0x00, 2]) + noise.tobytes())

# ---- image_file: tiny PNG, 16-bit PNG, PGM, TIFF, a colour PNG (refused) ------------------------
spot8 = np.frombuffer(spot_image(24, 20, 11.2, 9.7, 1.6, 200, 10, False), np.uint8).reshape(20, 24)
spot16 = (spot8.astype(np.uint16) * 200)
for name, img, ext in [("spot8.png", spot8, ".png"), ("spot16.png", spot16, ".png"), ("spot.pgm", spot8, ".pgm"),
                       ("spot16.tif", spot16, ".tif"), ("colour.png", cv2.merge([spot8, spot8, spot8]), ".png")]:
    ok, data = cv2.imencode(ext, img)
    assert ok
    put("image_file", name, data.tobytes())

# ---- observations_csv and result_json: from the real tools --------------------------------------
if len(sys.argv) > 1:
    goniocal = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        csv, truth, result = (os.path.join(tmp, n) for n in ("obs.csv", "truth.json", "RESULT.json"))
        subprocess.run([goniocal, "simulate", "-o", csv, "--truth", truth, "--grid", "-2:2:1", "--distance", "A=2.5",
                        "--distance", "B=5"], check=True, stdout=subprocess.DEVNULL)
        subprocess.run([goniocal, "solve", csv, "--image-size", "2048x2048", "--pixel-pitch-um", "5.5",
                        "--focal-mm", "25", "-o", result], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for name, path, target in [("simulated.csv", csv, "observations_csv"), ("truth.json", truth, "result_json"),
                                   ("RESULT.json", result, "result_json")]:
            with open(path, "rb") as f:
                put(target, name, f.read())
put("observations_csv", "by_hand.csv", "# a comment, then extra columns in another order\r\n"
    "v,u,phi_deg,psi_deg,point,note\r\n\r\n844.9,1133.7,-2,-2,L1,first\r\n850.25,1054,-1.5,-2,L1,\r\n"
    "700,900,0,0,L2,x\n")
