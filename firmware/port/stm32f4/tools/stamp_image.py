#!/usr/bin/env python3
"""Stamps the version record of a linked firmware image and writes its .bin and .hex.

The record (layout in ../README.md) sits at image offset 0x200. After linking, this fills in the
fields that must not force a recompile: image size, git build id, image CRC and record CRC. The
.elf is updated in place (objcopy --update-section), so .elf, .bin and .hex carry the same record.
"""
import argparse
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
OFF_BUILD_ID = 0x3C
BUILD_ID_LEN = 48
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


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--elf", required=True)
    parser.add_argument("--objcopy", required=True)
    parser.add_argument("--source-dir", required=True, help="git tree the build id comes from")
    parser.add_argument("--bin", required=True)
    parser.add_argument("--hex", required=True)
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
    size, crc = struct.unpack_from("<I", record, OFF_IMAGE_SIZE)[0], struct.unpack_from(
        "<I", record, OFF_IMAGE_CRC)[0]
    build_id = record[OFF_BUILD_ID:OFF_BUILD_ID + BUILD_ID_LEN].rstrip(b"\0").decode()
    print(f"stamped {os.path.basename(args.elf)}: {size} bytes, crc32 0x{crc:08x}, build {build_id}")


if __name__ == "__main__":
    main()
