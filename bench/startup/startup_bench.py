#!/usr/bin/env python3
"""Process start-up of goniocal's programs against a C++ program that links only libstdc++.

    bench/startup/startup_bench.py BUILD_DIR [--runs N] [--old PATH]

Runs each command N times (default 51), interleaved round by round so that a change of load
hits every command alike, and prints the median wall time, the median CPU time of the child
(user + system) and the number of shared libraries it loads (ldd). Baselines in the same run:
`plain` (compiled here with g++: main() printing a std::string), and "goniocal --version with
libopencv_imgcodecs preloaded", which loads what every goniocal loaded before host/imageio
(imgcodecs and the GDAL tree behind it); --old PATH adds a goniocal built from an older commit.
"""
import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

IMGCODECS = "/usr/lib/x86_64-linux-gnu/libopencv_imgcodecs.so.406"


def library_count(binary, env):
    out = subprocess.run(["ldd", binary], capture_output=True, text=True, env=env).stdout
    return sum(1 for line in out.splitlines() if ".so" in line)


def run_once(cmd, env):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall * 1e3, cpu * 1e3


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("build_dir")
    parser.add_argument("--runs", type=int, default=51)
    parser.add_argument("--old", help="a goniocal binary of an older commit")
    args = parser.parse_args()

    tmp = tempfile.mkdtemp(prefix="goniocal-startup-")
    plain = os.path.join(tmp, "plain")
    with open(plain + ".cpp", "w") as f:
        f.write('#include <cstdio>\n#include <string>\n'
                'int main(int argc, char**) { std::string s = "plain"; std::printf("%s\\n", s.c_str()); return argc > 9; }\n')
    subprocess.run(["g++", "-O2", plain + ".cpp", "-o", plain], check=True)

    goniocal = os.path.join(args.build_dir, "host/cli/goniocal")
    emulator = os.path.join(args.build_dir, "firmware/port/sim/goniocal-emulator")
    rig_emulator = os.path.join(args.build_dir, "host/emulation/goniocal-rig-emulator")
    env = dict(os.environ)
    preloaded = dict(env, LD_PRELOAD=IMGCODECS)
    cases = [("plain C++ (libstdc++ only)", [plain], env),
             ("goniocal --version", [goniocal, "--version"], env),
             ("goniocal --version, imgcodecs preloaded (the old link)", [goniocal, "--version"], preloaded),
             ("goniocal-emulator --help", [emulator, "--help"], env),
             ("goniocal-rig-emulator --help", [rig_emulator, "--help"], env)]
    if args.old:
        cases.append(("old goniocal --version (--old)", [args.old, "--version"], env))
    walls = {c[0]: [] for c in cases}
    cpus = {c[0]: [] for c in cases}
    for _ in range(args.runs):
        for label, cmd, e in cases:
            wall, cpu = run_once(cmd, e)
            walls[label].append(wall)
            cpus[label].append(cpu)
    with open("/proc/loadavg") as f:
        load = f.read().split()[:3]
    print(f"# {args.runs} runs each, interleaved; load average at the end {' '.join(load)}")
    base_wall = statistics.median(walls[cases[0][0]])
    base_cpu = statistics.median(cpus[cases[0][0]])
    print(f"{'command':58s} {'libs':>5s} {'wall ms':>8s} {'x plain':>8s} {'cpu ms':>7s} {'x plain':>8s}")
    for label, cmd, e in cases:
        wall, cpu = statistics.median(walls[label]), statistics.median(cpus[label])
        libs = library_count(cmd[0], e)
        print(f"{label:58s} {libs:5d} {wall:8.1f} {wall / base_wall:8.1f} {cpu:7.1f} {cpu / max(base_cpu, 0.1):8.1f}")


if __name__ == "__main__":
    sys.exit(main())
