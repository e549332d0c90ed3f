#!/usr/bin/env python3
"""Stamps the version record of a linked firmware image and writes its .bin and .hex.

The record (layout in ../README.md) sits at image offset 0x200. After linking, this fills in the
fields that must not force a recompile: image size, git build id, image CRC and record CRC. The
.elf is updated in place (objcopy --update-section), so .elf, .bin and .hex carry the same record.
"""
import argparse
import hashlib
import json
import os
import struct
import subprocess
import sys
import tempfile
import zlib

RECORD_OFFSET = 0x200
RECORD_SIZE = 128
MAGIC = 0x4C414347  # "GCAL"
RECORD_VERSION = 1
OFF_IMAGE_SIZE = 0x0C
OFF_IMAGE_CRC = 0x10
OFF_BUILD_ID32 = 0x18
OFF_FIRMWARE_VERSION = 0x1C
FIRMWARE_VERSION_LEN = 32
OFF_BUILD_ID = 0x3C
BUILD_ID_LEN = 48
OFF_BOARD_NAME = 0x6C
BOARD_NAME_LEN = 16
OFF_RECORD_CRC = 0x7C


def fail(message):
    sys.exit(f"stamp_image.py: {message}")


def git(source_dir, *args):
    try:
        out = subprocess.run(["git", "-C", source_dir, *args],
                             capture_output=True, text=True, check=True, timeout=30)
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def git_build_id(source_dir):
    """(text, number): the abbreviated commit, "-dirty" when the tree has changes, and the commit's
    first 32 bits. Tags are left out so the text fits the 16-byte build-id field of IDENTIFY."""
    text = git(source_dir, "describe", "--always", "--dirty", "--abbrev=9", "--exclude=*") or "unknown"
    commit = git(source_dir, "rev-parse", "HEAD")
    return text, int(commit[:8], 16) if len(commit) >= 8 else 0


def image_crc(image):
    """CRC-32/IEEE of the whole image with the two CRC fields of the record read as zero."""
    patched = bytearray(image)
    for field in (OFF_IMAGE_CRC, OFF_RECORD_CRC):
        at = RECORD_OFFSET + field
        patched[at:at + 4] = b"\0\0\0\0"
    return zlib.crc32(patched) & 0xFFFFFFFF


def text_field(record, offset, length):
    return record[offset:offset + length].split(b"\0", 1)[0].decode("ascii", "replace")


def read_record(image):
    """The stamped record of a .bin as a dict, after checking magic, both CRCs and the size.
    Raises ValueError naming the failed check. Also used by tests/qemu/check_rig_info.py."""
    record = image[RECORD_OFFSET:RECORD_OFFSET + RECORD_SIZE]
    if len(record) < RECORD_SIZE or struct.unpack_from("<I", record, 0)[0] != MAGIC:
        raise ValueError(f"no version record at offset 0x{RECORD_OFFSET:x}")
    size, stamped_crc = struct.unpack_from("<II", record, OFF_IMAGE_SIZE)
    if zlib.crc32(record[:OFF_RECORD_CRC]) != struct.unpack_from("<I", record, OFF_RECORD_CRC)[0]:
        raise ValueError("the version record's own CRC does not match")
    if size != len(image):
        raise ValueError(f"the image is {len(image)} bytes, its record says {size}")
    if image_crc(image) != stamped_crc:
        raise ValueError("the image CRC does not match its record")
    return {
        "image_size": size,
        "image_crc32": stamped_crc,
        "build_id32": struct.unpack_from("<I", record, OFF_BUILD_ID32)[0],
        "firmware_version": text_field(record, OFF_FIRMWARE_VERSION, FIRMWARE_VERSION_LEN),
        "build_id": text_field(record, OFF_BUILD_ID, BUILD_ID_LEN),
        "board_name": text_field(record, OFF_BOARD_NAME, BOARD_NAME_LEN),
    }


def stamp(image, build_id, build_id32):
    if len(image) < RECORD_OFFSET + RECORD_SIZE:
        fail(f"image is {len(image)} bytes, too short to hold the version record")
    record = bytearray(image[RECORD_OFFSET:RECORD_OFFSET + RECORD_SIZE])
    magic, version, size = struct.unpack_from("<IHH", record, 0)
    if magic != MAGIC or version != RECORD_VERSION or size != RECORD_SIZE:
        fail(f"no version record at offset 0x{RECORD_OFFSET:x} "
             f"(magic 0x{magic:08x}, version {version}, size {size})")
    encoded_id = build_id.encode("ascii", "replace")[:BUILD_ID_LEN - 1]
    struct.pack_into("<I", record, OFF_IMAGE_SIZE, len(image))
    struct.pack_into("<I", record, OFF_BUILD_ID32, build_id32)
    record[OFF_BUILD_ID:OFF_BUILD_ID + BUILD_ID_LEN] = encoded_id.ljust(BUILD_ID_LEN, b"\0")
    stamped = bytearray(image)
    stamped[RECORD_OFFSET:RECORD_OFFSET + RECORD_SIZE] = record
    struct.pack_into("<I", record, OFF_IMAGE_CRC, image_crc(stamped))
    struct.pack_into("<I", record, OFF_RECORD_CRC, zlib.crc32(record[:OFF_RECORD_CRC]) & 0xFFFFFFFF)
    return bytes(record)


def objcopy(tool, *args):
    result = subprocess.run([tool, *args], capture_output=True, text=True)
    if result.returncode != 0:
        fail(f"{tool} {' '.join(args)} failed: {result.stderr.strip()}")


def write_record_json(path, fields, files):
    """The version record beside the image (the packaged firmware's), written atomically."""
    document = dict(fields)
    document["image_crc32"] = f"0x{fields['image_crc32']:08x}"
    document["build_id32"] = f"0x{fields['build_id32']:08x}"
    document["sha256"] = {}
    for name in files:
        with open(name, "rb") as f:
            document["sha256"][os.path.basename(name)] = hashlib.sha256(f.read()).hexdigest()
    partial = path + ".partial"
    with open(partial, "w", encoding="ascii") as f:
        json.dump(document, f, indent=2)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(partial, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--elf", required=True)
    parser.add_argument("--objcopy", required=True)
    parser.add_argument("--source-dir", required=True, help="git tree the build id comes from")
    parser.add_argument("--bin", required=True)
    parser.add_argument("--hex", required=True)
    parser.add_argument("--record-json", help="also write the record and the files' SHA-256 as JSON")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        raw_bin = os.path.join(tmp, "raw.bin")
        objcopy(args.objcopy, "-O", "binary", args.elf, raw_bin)
        with open(raw_bin, "rb") as f:
            image = f.read()
        record = stamp(image, *git_build_id(args.source_dir))
        record_file = os.path.join(tmp, "record.bin")
        with open(record_file, "wb") as f:
            f.write(record)
        objcopy(args.objcopy, "--update-section", f".build_info={record_file}", args.elf)

    objcopy(args.objcopy, "-O", "binary", args.elf, args.bin)
    objcopy(args.objcopy, "-O", "ihex", args.elf, args.hex)
    with open(args.bin, "rb") as f:
        final = f.read()
    if final[RECORD_OFFSET:RECORD_OFFSET + RECORD_SIZE] != record:
        fail(f"{args.bin} does not carry the stamped record")
    try:
        fields = read_record(final)
    except ValueError as error:
        fail(f"{args.bin}: {error}")
    if args.record_json:
        write_record_json(args.record_json, fields, [args.elf, args.bin, args.hex])
    print(f"stamped {os.path.basename(args.elf)}: {fields['image_size']} bytes, "
          f"crc32 0x{fields['image_crc32']:08x}, build {fields['build_id']}")


if __name__ == "__main__":
    main()
