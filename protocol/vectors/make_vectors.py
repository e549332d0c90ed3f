#!/usr/bin/env python3
"""Writes protocol/vectors/{frames.txt,messages.json} from SPEC.md alone.

This is a second, independent implementation of the framing (zlib's CRC-32, a COBS encoder
written from the paper) and of the payload layouts, so the C library is checked against
something other than itself. Run it after changing SPEC.md and commit the outputs.
"""
import json
import struct
import zlib
from pathlib import Path

HEADER_FIELDS = ("version", "seq", "ack", "type", "flags")
FMT = {"u8": "B", "u16": "H", "u32": "I", "i32": "i", "u64": "Q"}

# Payload layouts, in wire order: (field, kind, count). Kinds text/bytes have a byte length.
RESPONSE_HEADER = [("request_seq", "u8", 1), ("status", "u8", 1), ("bad_field", "u8", 1)]
LAYOUTS = {
    "link_reset": [("nonce", "u32", 1)],
    "identify_reply": [
        ("protocol_major", "u8", 1), ("protocol_minor", "u8", 1), ("axis_count", "u8", 1),
        ("capabilities", "u32", 1), ("message_table_hash", "u32", 1), ("tick_hz", "u32", 1),
        ("firmware_version", "text", 16), ("build_id", "text", 16), ("mcu_id", "bytes", 12),
        ("board_name", "text", 16), ("counts_per_rev", "u32", 2),
        ("soft_limit_min", "i32", 2), ("soft_limit_max", "i32", 2),
        ("link_window", "u8", 1)],  # since 1.1
    "status_reply": [
        ("state", "u8", 1), ("fault_cause", "u8", 1), ("fault_axis", "u8", 1),
        ("commanded", "i32", 2), ("encoder", "i32", 2), ("axis_flags", "u8", 2),
        ("uptime_ticks", "u64", 1), ("trigger_count", "u32", 1), ("crc_errors", "u32", 1),
        ("framing_errors", "u32", 1), ("retransmits", "u32", 1), ("duplicates", "u32", 1),
        ("out_of_order", "u32", 1),
        # since 1.1
        ("target", "i32", 2), ("version_errors", "u32", 1), ("held", "u32", 1),
        ("rx_overruns", "u32", 1)],
    "config_set_request": [("param", "u16", 1), ("value", "i32", 1)],
    "config_reply": [("param", "u16", 1), ("value", "i32", 1)],
    "move_request": [("axis_mask", "u8", 1), ("mode", "u8", 1), ("flags", "u8", 1),
                     ("target", "i32", 2)],
    "home_request": [("axis_mask", "u8", 1)],
    "triggered_event": [("trigger_count", "u32", 1), ("encoder", "i32", 2),
                        ("settle_time_ticks", "u32", 1), ("timestamp_ticks", "u64", 1)],
    "fault_event": [("cause", "u8", 1), ("axis", "u8", 1), ("encoder", "i32", 2)],
}
# What a 1.0 peer sends: the layouts before the fields appended in 1.1 (SPEC.md 7).
LAYOUTS["status_reply_1_0"] = LAYOUTS["status_reply"][:13]


def cobs_encode(data: bytes) -> bytes:
    out = bytearray()
    block = bytearray()
    for i, b in enumerate(data):
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
            continue
        block.append(b)
        if len(block) == 254:
            out += b"\xff" + block
            block = bytearray()
            if i == len(data) - 1:
                return bytes(out)  # a full block at the end needs no closing code byte
    out += bytes([len(block) + 1]) + block
    return bytes(out)


def encode_fields(layout, values) -> bytes:
    out = bytearray()
    for name, kind, count in layout:
        v = values[name]
        if kind == "text":
            raw = v.encode("ascii")
            out += raw + b"\0" * (count - len(raw))
        elif kind == "bytes":
            out += bytes.fromhex(v)
        else:
            items = v if count > 1 else [v]
            out += struct.pack("<%d%s" % (count, FMT[kind]), *items)
    return bytes(out)


def frame(header, payload: bytes) -> bytes:
    raw = bytes(header[k] for k in HEADER_FIELDS) + payload
    raw += struct.pack("<I", zlib.crc32(raw))
    return b"\0" + cobs_encode(raw) + b"\0"


def vec(name, header, layout=None, fields=None, response=None):
    payload = b""
    if response is not None:
        payload += encode_fields(RESPONSE_HEADER, response)
    if layout is not None and (response is None or response["status"] == 0):
        payload += encode_fields(LAYOUTS[layout], fields)
    h = dict(zip(HEADER_FIELDS, header))
    return {"name": name, "header": h, "response": response, "layout": layout,
            "fields": fields, "payload": payload.hex(), "frame": frame(h, payload).hex()}


def main():
    identify = {
        "protocol_major": 1, "protocol_minor": 1, "axis_count": 2, "capabilities": 0x0B,
        "message_table_hash": 0x119747CC, "tick_hz": 1000000,
        "firmware_version": "0.1.0", "build_id": "g1a2b3c4d", "mcu_id": "1f0038000d51353532383931",
        "board_name": "goniocal-f405", "counts_per_rev": [1048576, 1048576],
        "soft_limit_min": [-524288, -131072], "soft_limit_max": [524288, 131072],
        "link_window": 8}
    status = {
        "state": 2, "fault_cause": 0, "fault_axis": 255, "commanded": [1000, -2000],
        "encoder": [1001, -1999], "axis_flags": [5, 5], "uptime_ticks": 0x123456789A,
        "trigger_count": 7, "crc_errors": 1, "framing_errors": 2, "retransmits": 3,
        "duplicates": 0, "out_of_order": 0, "target": [1000, -2000], "version_errors": 4,
        "held": 5, "rx_overruns": 6}
    status_1_0 = {k: status[k] for k, _, _ in LAYOUTS["status_reply_1_0"]}
    vectors = [
        vec("ack", (1, 3, 9, 0x00, 0)),
        vec("link_reset", (1, 0, 0, 0x01, 0), "link_reset", {"nonce": 0xC0FFEE01}),
        vec("link_reset_ack", (1, 0, 0, 0x02, 0), "link_reset", {"nonce": 0xC0FFEE01}),
        vec("identify_request", (1, 0, 0, 0x10, 1)),
        vec("identify_reply", (1, 0, 1, 0x90, 1), "identify_reply", identify,
            {"request_seq": 0, "status": 0, "bad_field": 0}),
        vec("get_status_reply", (1, 1, 2, 0x91, 1), "status_reply", status,
            {"request_seq": 1, "status": 0, "bad_field": 0}),
        vec("get_status_reply_1_0", (1, 1, 2, 0x91, 1), "status_reply_1_0", status_1_0,
            {"request_seq": 1, "status": 0, "bad_field": 0}),
        vec("config_set_request", (1, 2, 2, 0x13, 1), "config_set_request",
            {"param": 0x0002, "value": -5}),
        vec("config_set_bad_value", (1, 2, 3, 0x93, 1), "config_reply", None,
            {"request_seq": 2, "status": 3, "bad_field": 2}),
        vec("home_request", (1, 3, 2, 0x14, 1), "home_request", {"axis_mask": 3}),
        vec("move_request", (1, 4, 3, 0x15, 1), "move_request",
            {"axis_mask": 3, "mode": 0, "flags": 1, "target": [262144, -65536]}),
        vec("move_not_homed", (1, 3, 5, 0x95, 1), None, None,
            {"request_seq": 4, "status": 4, "bad_field": 0}),
        vec("triggered_event", (1, 4, 5, 0x42, 1), "triggered_event",
            {"trigger_count": 1, "encoder": [262145, -65535], "settle_time_ticks": 152000,
             "timestamp_ticks": 98765432101}),
        vec("fault_event", (1, 5, 5, 0x43, 1), "fault_event",
            {"cause": 1, "axis": 0, "encoder": [0, 0]}),
    ]
    here = Path(__file__).resolve().parent
    (here / "messages.json").write_text(json.dumps(vectors, indent=1) + "\n")
    lines = ["# Frame test vectors, generated by make_vectors.py from SPEC.md (do not edit).",
             "# name version seq ack type flags payload-hex-or-dash frame-hex (with both 0x00 delimiters)"]
    for v in vectors:
        h = v["header"]
        lines.append("%s %d %d %d %d %d %s %s" % (v["name"], h["version"], h["seq"], h["ack"],
                                                  h["type"], h["flags"], v["payload"] or "-",
                                                  v["frame"]))
    (here / "frames.txt").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
