#!/usr/bin/env python3
"""Runs `goniocal rig info --json` (the COMMAND) and checks its answer against the firmware
image's own version record: firmware version, build id and board must be the record's, the
message table must match this host's, and a freshly booted rig must be unhomed.

    check_rig_info.py --image image.bin -- COMMAND...
"""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "firmware", "port",
                                "stm32f4", "tools"))
import stamp_image  # noqa: E402  (the one reader of the record layout)

IDENTIFY_TEXT_FIELD = 16  # IDENTIFY's text fields are 16 bytes; longer record texts are cut


def fail(message):
    sys.exit(f"check_rig_info.py: {message}")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--image", required=True)
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    with open(args.image, "rb") as f:
        try:
            record = stamp_image.read_record(f.read())
        except ValueError as error:
            fail(f"{args.image}: {error}")

    result = subprocess.run(command, capture_output=True, text=True, timeout=60)
    if result.returncode != 0:
        fail(f"{' '.join(command)} exited {result.returncode}:\n{result.stderr}")
    try:
        info = json.loads(result.stdout)
        identity, status = info["identity"], info["status"]
    except (ValueError, KeyError) as error:
        fail(f"unexpected output ({error}):\n{result.stdout}")

    expected = {"firmware_version": record["firmware_version"], "build_id": record["build_id"],
                "board": record["board_name"]}
    for key, want in expected.items():
        if identity.get(key) != want[:IDENTIFY_TEXT_FIELD]:
            fail(f"identity.{key} is {identity.get(key)!r}, the image's record says {want!r}")
    if identity.get("message_table_matches") is not True:
        fail(f"message table {identity.get('message_table_hash')} differs from the host's")
    if status.get("state") != "unhomed" or any(a.get("homed") for a in status.get("axes", [])):
        fail(f"a freshly booted rig should be unhomed: {json.dumps(status)}")
    print(f"rig info: firmware {identity['firmware_version']}, build {identity['build_id']}, "
          f"board {identity['board']}, state {status['state']}")


if __name__ == "__main__":
    main()
