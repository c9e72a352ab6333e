#!/usr/bin/python3
"""One simulated flight of the cross-built binaries, each run through the emulator:

  flight.py EMULATOR BIN_DIR CONFIG

skein-sim (the lab of CONFIG, config/sim.yaml: drones on 127.0.0.11.., NatNet mocap) and skeind
start under EMULATOR (qemu-aarch64); skeinctl, under it too, waits until every drone is linked and
tracked, starts the formation, waits for "flying", stops, waits for "idle"; then the sim's ground
truth must show every drone landed, the flight log must exist, and skeind must exit 0 on SIGTERM.
Loopback only. Bounded waits: generous, as under emulation everything is slower; nothing asserts
how fast anything happens. Exits 0 on success, 1 with the reason and the processes' logs.
"""
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

EMU, BIN, CONFIG = sys.argv[1:4]
T0 = time.monotonic()


def say(msg):
    print(f"[flight {time.monotonic() - T0:6.1f} s] {msg}", flush=True)


def wait_until(pred, timeout, step=0.5):
    end = time.monotonic() + timeout
    while True:
        if pred():
            return True
        if time.monotonic() > end:
            return False
        time.sleep(step)


def without_dds(config, tmp):
    """A copy of CONFIG without its `dds:` section (up to the next blank line): the static cross
    build has no Cyclone DDS (Debian ships no arm64 package it could link statically), and a
    skeind built without DDS refuses the section."""
    with open(config) as f:
        text = f.read()
    start = text.find("\ndds:\n")
    if start >= 0:
        end = text.find("\n\n", start + 1)
        text = text[:start + 1] + (text[end + 2:] if end >= 0 else "")
    path = os.path.join(tmp, "sim.yaml")
    with open(path, "w") as f:
        f.write(text)
    return path


def main(tmp):
    config = without_dds(CONFIG, tmp)
    sock = os.path.join(tmp, "skeind.sock")
    gt = os.path.join(tmp, "gt.csv")
    flights = os.path.join(tmp, "flights")
    procs = {}

    def start(name, args):
        out = open(os.path.join(tmp, name + ".log"), "w")
        procs[name] = (subprocess.Popen([EMU, os.path.join(BIN, name)] + args, stdout=out,
                                        stderr=subprocess.STDOUT), out.name)

    def log(name):
        with open(procs[name][1]) as f:
            return f.read()

    def ctl(*args):
        r = subprocess.run([EMU, os.path.join(BIN, "skeinctl"), "--socket", sock] + list(args),
                           capture_output=True, text=True, timeout=60)
        return r.returncode, r.stdout + r.stderr

    def status():
        rc, out = ctl("--json", "status")
        try:
            j = json.loads(out) if rc == 0 else {}
        except ValueError:
            return {}
        return j.get("status", j)

    def linked():
        s = status()
        ds = s.get("drones", [])
        return ds and all(d.get("link") == "ok" and 0 <= d.get("mocap_age_ms", -1) <= 200
                          for d in ds)

    def landed():
        last = {}
        try:
            with open(gt) as f:
                for row in csv.reader(f):
                    if len(row) == 10 and row[0] != "time":
                        last[row[1]] = row
        except OSError:
            return False
        return bool(last) and all(r[9] == "landed" and float(r[4]) <= 0.05 for r in last.values())

    def fail(why):
        say("FAIL: " + why)
        for name in procs:
            print(f"---- {name} log ----\n{log(name)[-4000:]}", flush=True)
        return 1

    try:
        start("skein-sim", ["--config", config, "--mocap", "natnet", "--ground-truth", gt])
        if not wait_until(lambda: "skein-sim ready" in log("skein-sim"), 60):
            return fail("skein-sim did not get ready")
        say("skein-sim ready")
        start("skeind", ["--config", config, "--socket", sock, "--log-dir", flights])
        if not wait_until(linked, 90):
            return fail("the drones did not all link and get tracked: " + json.dumps(status()))
        say("every drone linked and tracked")
        rc, out = ctl("start")
        if rc != 0:
            return fail("skeinctl start: " + out)
        if not wait_until(lambda: status().get("state") == "flying", 120):
            return fail("not flying: " + json.dumps(status()))
        say("flying")
        rc, out = ctl("stop")
        if rc != 0:
            return fail("skeinctl stop: " + out)
        if not wait_until(lambda: status().get("state") == "idle", 120):
            return fail("not back to idle: " + json.dumps(status()))
        if not wait_until(landed, 30):
            return fail("the ground truth does not show every drone landed")
        say("idle, every drone landed in the sim's ground truth")
        if not any(os.path.isfile(os.path.join(flights, d, "ticks.csv"))
                   for d in (os.listdir(flights) if os.path.isdir(flights) else [])):
            return fail("no flight log (ticks.csv) under " + flights)
        procs["skeind"][0].send_signal(signal.SIGTERM)
        rc = procs["skeind"][0].wait(timeout=60)
        if rc != 0:
            return fail(f"skeind exited {rc} on SIGTERM")
        say("skeind exited 0")
        return 0
    finally:
        for p, _ in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()


if __name__ == "__main__":
    with tempfile.TemporaryDirectory(prefix="skein-cross-flight-") as d:
        sys.exit(main(d))
