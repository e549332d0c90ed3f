#!/usr/bin/env python3
"""Boots a firmware image in QEMU (netduinoplus2, USART1 on a TCP socket) and runs a host command
against it; QEMU is always stopped, whatever happens.

    run_qemu.py --qemu qemu-system-arm --elf image.elf [--timeout S] [--corrupt-last-byte]
                -- COMMAND... {port} ...

QEMU listens on port 0, so the kernel picks a free port and no other process can race for it;
the port is read from QEMU's "waiting for connection" line and replaces every {port} (and
tcp://127.0.0.1:{port}) in COMMAND. `wait=on` holds the guest until the command connects, so no
early byte is lost; `nodelay=on` turns Nagle's algorithm off on QEMU's side (QEMU writes the
guest's bytes one at a time: with Nagle, each reply waited ~40 ms for the host's delayed ACK);
`-icount` makes guest time advance with executed instructions.
--corrupt-last-byte boots a copy of the image with its last loaded flash byte inverted (the end
of the initial values of .data, which nothing reads before the boot-time image check).
Exit status: the command's, or 2 when QEMU did not start or the timeout expired.
"""
import argparse
import ctypes
import re
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time

WAITING = re.compile(r"waiting for connection on: disconnected:tcp:127\.0\.0\.1:(\d+)")


def corrupt_last_loaded_byte(elf, directory):
    """Copies an ELF32 little-endian image and inverts the byte at the highest load address."""
    data = bytearray(open(elf, "rb").read())
    phoff, = struct.unpack_from("<I", data, 0x1C)
    phentsize, phnum = struct.unpack_from("<HH", data, 0x2A)
    last = None  # (load address of the last byte, its file offset)
    for i in range(phnum):
        p_type, p_offset, _, p_paddr, p_filesz = struct.unpack_from("<IIIII", data, phoff + i * phentsize)
        if p_type == 1 and p_filesz > 0:  # PT_LOAD
            candidate = (p_paddr + p_filesz - 1, p_offset + p_filesz - 1)
            last = max(last, candidate) if last else candidate
    if last is None:
        sys.exit(f"run_qemu.py: {elf} has no loadable segment")
    data[last[1]] ^= 0xFF
    copy = os.path.join(directory, "corrupted.elf")
    open(copy, "wb").write(data)
    print(f"run_qemu.py: inverted the byte at 0x{last[0]:08x} in {copy}", flush=True)
    return copy


def die_with_parent():
    """Runs in the QEMU child: if this script is killed (e.g. by CTest), QEMU goes too."""
    PR_SET_PDEATHSIG = 1
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


def start_qemu(qemu, elf):
    command = [qemu, "-M", "netduinoplus2", "-nographic", "-monitor", "none",
               "-kernel", elf,
               "-chardev", "socket,id=link,host=127.0.0.1,port=0,server=on,wait=on,nodelay=on",
               "-serial", "chardev:link",
               "-icount", "shift=4,sleep=off"]
    print("run_qemu.py: " + " ".join(command), flush=True)
    return subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, preexec_fn=die_with_parent)


def read_port(qemu_process, deadline):
    """QEMU prints the listening address before it waits; anything else it prints is an error."""
    seen = []
    while time.monotonic() < deadline:
        line = qemu_process.stdout.readline()
        if not line:
            break
        seen.append(line.rstrip())
        match = WAITING.search(line)
        if match:
            return int(match.group(1))
    sys.exit("run_qemu.py: QEMU did not start listening:\n" + "\n".join(seen))


def stop(process):
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--qemu", required=True)
    parser.add_argument("--elf", required=True)
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--corrupt-last-byte", action="store_true")
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("no command given after --")

    deadline = time.monotonic() + args.timeout
    scratch = tempfile.mkdtemp(prefix="run_qemu_")
    elf = corrupt_last_loaded_byte(args.elf, scratch) if args.corrupt_last_byte else args.elf
    qemu = start_qemu(args.qemu, elf)
    try:
        port = read_port(qemu, deadline)
        command = [part.replace("{port}", str(port)) for part in command]
        print("run_qemu.py: " + " ".join(command), flush=True)
        try:
            result = subprocess.run(command, timeout=max(1.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            print(f"run_qemu.py: timed out after {args.timeout} s", file=sys.stderr)
            return 2
        if qemu.poll() is not None:
            print(f"run_qemu.py: QEMU exited early with status {qemu.returncode}:\n"
                  + qemu.stdout.read(), file=sys.stderr)
            return result.returncode or 2
        return result.returncode
    finally:
        stop(qemu)
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
