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

# ---- scene: the emulated rig's scene file (keys as host/emulation/emulated_rig.h documents) -------
put("scene", "two_leds.json", """{
  "intrinsics": {"ax": 4570.0, "ay": 4571.5, "u0": 1030.2, "v0": 1018.7, "k1": -0.12, "k2": 0.05, "p1": 1e-4},
  "rotation_deg": [0.2, -0.3, 0.1], "t_rc_mm": [1.5, -2.0, 3.0],
  "points": [{"id": "near", "distance_m": 2.5, "direction": [0.002, -0.001, 1]},
             {"id": "far", "distance_m": 5.0}],
  "lit": "far", "drift_px_per_hour": [0.05, -0.02]
}
""")
put("scene", "board.json", '{"board": {"spec": "improved", "distance_m": 1.2, "rotation_deg": [5, -3, 20]}, '
    '"points": [{"id": "L1"}]}\n')
put("scene", "plain_board.json", '{"board": {"spec": "plain:9x6:30"}}\n')

# ---- plant_config: the emulator's plant file (firmware/port/sim/plant_config.cpp) --------------
put("plant_config", "both_axes.json", """{
  "axes": {
    "psi": {"steps_per_rev": 2304000, "counts_per_rev": 8388608, "natural_hz": 18, "damping_ratio": 0.04,
            "gear_error_arcsec": 6, "gear_error_period_deg": 2, "encoder_error_counts": 0.2,
            "encoder_error_period_deg": 0.087890625, "index_deg": 1.2345, "limit_neg_deg": -96,
            "limit_pos_deg": 96, "start_deg": -0.4, "encoder_offset": 123456},
    "phi": {"natural_hz": 25, "index_deg": 2.5, "start_deg": 0.3, "encoder_offset": -7654321}
  },
  "camera": {"exposure_delay_us": 30, "exposure_us": 2000}
}
""")
put("plant_config", "stiff_short.json", '{"axes": {"phi": {"natural_hz": 2000, "damping_ratio": 10, '
    '"limit_neg_deg": -5, "limit_pos_deg": 5, "start_deg": 0}}}\n')


# ---- firmware_image: byte 0 the format (0 .bin, 1 .hex, 2 .elf), then the file -----------------
def lcg_bytes(n, seed):  # tests/flash/stamped_image.h with_payload
    out = bytearray()
    for _ in range(n):
        seed = (seed * 1664525 + 1013904223) & 0xffffffff
        out.append(seed >> 24)
    return out


def stamped_image(size=0x400, payload_seed=7):
    """A tiny valid image: vector table, pseudo-random code, the version record (layout in
    firmware/port/stm32f4/build_info.h, as tests/flash/stamped_image.h with_record writes it)."""
    b = bytearray(struct.pack("<II", 0x20001000, 0x08000101)) + lcg_bytes(0x200 - 8, payload_seed)
    b += b"\xff" * (size - len(b))
    at = 0x200
    b[at:at + 128] = bytes(128)
    struct.pack_into("<IHHII", b, at, 0x4C414347, 1, 128, 0x08000000, size)
    struct.pack_into("<H", b, at + 0x14, 0x413)
    b[at + 0x1C:at + 0x1C + 5] = b"9.8.7"
    b[at + 0x3C:at + 0x3C + 10] = b"test-build"
    b[at + 0x6C:at + 0x6C + 13] = b"goniocal-f405"
    struct.pack_into("<I", b, at + 0x10, zlib.crc32(bytes(b)))
    struct.pack_into("<I", b, at + 0x7C, zlib.crc32(bytes(b[at:at + 0x7C])))
    return bytes(b)


def intel_hex(base, data):
    def rec(kind, offset, payload):
        body = bytes([len(payload), offset >> 8, offset & 0xff, kind]) + payload
        return ":%s%02X\n" % (body.hex().upper(), -sum(body) & 0xff)
    out = rec(4, 0, struct.pack(">H", base >> 16))
    for i in range(0, len(data), 16):
        out += rec(0, (base + i) & 0xffff, data[i:i + 16])
    return out + rec(1, 0, b"")


def elf32_arm(segments):
    """ELF32 little-endian ARM executable with one PT_LOAD per (physical address, bytes)."""
    phoff, phsize = 52, 32
    data_at = phoff + phsize * len(segments)
    header = b"\x7fELF" + bytes([1, 1, 1]) + bytes(9)
    header += struct.pack("<HHIIIIIHHHHHH", 2, 40, 1, 0x08000101, phoff, 0, 0x05000000, 52, phsize,
                          len(segments), 40, 0, 0)
    phdrs, blobs = b"", b""
    for address, blob in segments:
        phdrs += struct.pack("<IIIIIIII", 1, data_at + len(blobs), address, address, len(blob), len(blob), 5, 4)
        blobs += blob
    return header + phdrs + blobs


image = stamped_image()
put("firmware_image", "stamped.bin", b"\x00" + image)
put("firmware_image", "stamped.hex", b"\x01" + intel_hex(0x08000000, image).encode())
put("firmware_image", "stamped.elf", b"\x02" + elf32_arm([(0x08000000, image[:0x300]), (0x08000300, image[0x300:])]))
put("firmware_image", "two_segments_gap.hex", b"\x01" + (intel_hex(0x08000000, image[:0x40])[:-12] +
    intel_hex(0x08010000, b"\x01\x02\x03\x04")).encode())


# ---- an3155: byte 0 the mode, then replies (16-bit length + bytes) to each write ----------------
ACK = b"\x79"


def reply(*parts):
    data = b"".join(parts)
    return struct.pack("<H", len(data)) + data


F4_COMMANDS = bytes([0x00, 0x01, 0x02, 0x11, 0x21, 0x31, 0x44, 0x63, 0x73, 0x82, 0x92])
identify = (reply(ACK, bytes([len(F4_COMMANDS), 0x31]) + F4_COMMANDS + ACK) +  # GET
            reply(ACK, b"\x01\x04\x13", ACK))                                   # GET_ID
flash = reply(ACK) + identify + reply(ACK) + reply(ACK)                          # sync, erase sector 0
for block in range(3):                                                           # the 4th is all 0xFF
    flash += reply(ACK) + reply(ACK) + reply(ACK)                                # command, address, data
for block in range(4):
    flash += reply(ACK) + reply(ACK) + reply(ACK, image[block * 256:(block + 1) * 256])
put("an3155", "flash_no_go", b"\x00" + flash)
put("an3155", "flash_go", b"\x02" + flash + reply(ACK) + reply(ACK))
put("an3155", "flash_verify_fails", b"\x02" + flash[:-1] + b"\x00")
put("an3155", "flash_wrong_chip", b"\x00" + reply(ACK) + identify.replace(b"\x04\x13", b"\x04\x19"))
commands = (reply(ACK) + identify + reply(ACK) + reply(ACK) + reply(ACK, bytes(range(0x35))) +  # read 0x35 bytes
            reply(ACK) + reply(ACK) + reply(ACK) +                                               # write
            reply(ACK) * 4 + reply(ACK, ACK) +                                                  # erase, mass erase, unprotect
            reply(ACK) + reply(ACK))                                                              # GO
put("an3155", "every_command", b"\x01\x12\x34" + commands)
put("an3155", "every_command_nack", b"\x01\x00\x00" + commands.replace(ACK, b"\x1f", 5))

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
