#!/usr/bin/python3
"""HIL test of the `goniocal rig ...` commands against `goniocal emulator` over a real pty.

usage: cli_hil.py GONIOCAL
Starts the emulator through the CLI's own launcher, then runs each rig command as a user
would, checking exit codes, JSON output and the emulator's ground truth."""
import json
import os
import socket
import subprocess
import sys
import tempfile
import time

GONIOCAL = sys.argv[1]
failures = []


def check(condition, what):
    if not condition:
        failures.append(what)
        print("FAIL:", what, flush=True)


def run(*args, expect=0):
    p = subprocess.run([GONIOCAL, *args], capture_output=True, text=True, timeout=120)
    check(p.returncode == expect,
          f"goniocal {' '.join(args)}: exit {p.returncode}, expected {expect}; stderr: {p.stderr.strip()}")
    return p


def control(path, command):
    with socket.socket(socket.AF_UNIX) as s:
        s.connect(path)
        s.sendall((command + "\n").encode())
        return s.makefile().readline().strip()


def main():
    tmp = tempfile.mkdtemp(prefix="cli_hil_")
    ctl = os.path.join(tmp, "control.sock")
    truth = os.path.join(tmp, "truth.csv")
    check(run("emulator", "--help").stdout.startswith("goniocal-emulator"), "emulator --help prints usage")
    run("emulator", "--speed", expect=2)
    bad_plant = os.path.join(tmp, "bad_plant.json")
    with open(bad_plant, "w") as f:
        json.dump({"axes": {"psi": {"natural_hz": 18, "dampnig_ratio": 0.1}}}, f)
    p = run("emulator", "--plant", bad_plant, expect=3)
    check("axes.psi.dampnig_ratio" in p.stderr and "unknown key" in p.stderr,
          f"a bad plant file names file and key: {p.stderr.strip()}")
    plant = os.path.join(tmp, "plant.json")
    with open(plant, "w") as f:  # a stiffer, better damped table with its index elsewhere
        json.dump({"axes": {"psi": {"natural_hz": 40, "damping_ratio": 0.2, "index_deg": -3.0}},
                   "camera": {"exposure_us": 500}}, f)
    emu = subprocess.Popen([GONIOCAL, "emulator", "--plant", plant, "--speed", "max", "--control", ctl,
                            "--ground-truth", truth],
                           stdout=subprocess.PIPE, text=True)
    try:
        pty = None
        for line in emu.stdout:
            if line.startswith("pty "):
                pty = line.split()[1]
            if line.strip() == "ready":
                break
        check(pty is not None, "the emulator prints its pty")
        port = ["--port", pty]

        p = run("rig", "move", *port, "--psi", "1", expect=7)  # a rig condition, not bad data
        check("not homed" in p.stderr.lower() and "home first" in p.stderr,
              f"move before home names the reason and what to do: {p.stderr.strip()}")

        homed = json.loads(run("rig", "home", *port, "--json").stdout)
        check(homed["homed"] == ["psi", "phi"], "home --json lists both axes")
        check(homed["status"]["state"] == "ready", "ready after homing")

        moved = json.loads(run("rig", "move", *port, "--psi", "12.5", "--phi", "-3", "--trigger", "--json").stdout)
        latched = moved["triggered"]["latched"]
        check(abs(moved["settled"]["position"]["psi"]["deg"] - 12.5) < 2e-4, "settled at the psi target")
        with open(truth) as f:
            rows = [r.split(",") for r in f.read().splitlines()[1:]]
        check(len(rows) == 1, "one ground-truth row per trigger")
        check(abs(latched["psi"]["counts"] - float(rows[0][6])) <= 1.25 and
              abs(latched["phi"]["counts"] - float(rows[0][7])) <= 1.25,
              f"latched counts {latched} match the ground truth {rows[0][6:8]}")

        rel = json.loads(run("rig", "move", *port, "--psi", "-1000", "--counts", "--relative", "--json").stdout)
        check(abs(rel["settled"]["position"]["psi"]["counts"] - (latched["psi"]["counts"] - 1000)) <= 4,
              "relative move in counts")

        trig = json.loads(run("rig", "trigger", *port, "--json").stdout)
        check(trig["trigger_count"] == 2, "trigger counts up")

        cfg = json.loads(run("rig", "config", "set", *port, "max_velocity_cps", "150000", "--axis", "psi",
                             "--json").stdout)
        check(abs(cfg["value"] - 150000) <= 4, f"max_velocity_cps set (in counts/s): {cfg}")
        native = json.loads(run("rig", "config", "get", *port, "MAX_SPEED", "--axis", "psi", "--json").stdout)
        check(native["value"] == round(150000 * 2304000 / 8388608), f"the same field in steps/s: {native}")
        p = run("rig", "config", "set", *port, "settle_window_counts", "0", expect=3)
        check("value" in p.stderr, f"a bad value is named: {p.stderr.strip()}")
        run("rig", "config", "get", *port, "no_such_thing", expect=2)
        run("rig", "config", "get", *port, "MAX_SPEED", expect=2)  # per axis: --axis needed
        names = json.loads(run("rig", "config", "list", "--json").stdout)
        check(any(n["name"] == "TRIGGER_DELAY" for n in names), "config list names firmware fields")

        status = json.loads(run("rig", "status", *port, "--json").stdout)
        check(status["state"] == "ready" and status["trigger_count"] == 2, f"status: {status['state']}")

        # A fault: status exits 7 and names it; clear is refused while the E-stop is pressed.
        watch = subprocess.Popen([GONIOCAL, "rig", "watch", *port, "--json", "--count", "1", "--duration-s", "20"],
                                 stdout=subprocess.PIPE, text=True)
        time.sleep(1.0)
        check(control(ctl, "estop on") == "ok", "inject estop")
        out, _ = watch.communicate(timeout=30)
        events = [json.loads(l) for l in out.splitlines() if l.strip()]
        check(len(events) == 1 and events[0]["event"] == "fault" and events[0]["cause"] == "emergency stop",
              f"watch streams the fault event: {events}")
        p = run("rig", "status", *port, "--json", expect=7)
        check(json.loads(p.stdout)["fault"] == "emergency stop", "status names the fault")
        run("rig", "clear-fault", *port, expect=7)
        check(control(ctl, "estop off") == "ok", "release estop")
        run("rig", "clear-fault", *port)
        run("rig", "move", *port, "--psi", "2", expect=7)  # the E-stop cost the home position
        run("rig", "home", *port, "--axis", "both")
        run("rig", "status", *port)
    finally:
        emu.terminate()
        emu.wait(timeout=10)
    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    print("all CLI HIL checks passed")
    return 0


sys.exit(main())
