#!/usr/bin/python3
"""tools/demo's config for N drones, without a flight: `tools/demo --config-only --drones 300`
against this build's skein-sim and skeind (argv: SOURCE_DIR BIN_DIR). The drones are skein-sim's
(--print-drones, sim::lab_drone_ip): 300 distinct loopback addresses, 240 per /24, host bytes
11-250; skeind --check-config and skein-sim both accept the file; an N past skein-sim's limit and
an N below 2 are refused with the reason. Exits 0 only if every check holds."""
import json
import os
import subprocess
import sys
import tempfile

import yaml

ROOT, BIN = sys.argv[1], sys.argv[2]
DEMO = os.path.join(ROOT, "tools", "demo")
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def demo(out, drones):
    return subprocess.run([DEMO, "--bin", BIN, "--drones", str(drones), "--config-only", "--out",
                           out], capture_output=True, text=True, timeout=120)


with tempfile.TemporaryDirectory(prefix="skein-demo-config-") as out:
    r = demo(out, 300)
    check(r.returncode == 0, f"tools/demo --drones 300 --config-only exits 0 ({r.stderr.strip()})")
    path = os.path.join(out, "config.yaml")
    with open(path) as f:
        cfg = yaml.safe_load(f)
    drones = cfg["drones"]
    check(len(drones) == 300, f"300 drones (got {len(drones)})")
    check([d["name"] for d in drones] == [f"uav{i}" for i in range(1, 301)], "named uav1..uav300")
    check([d["body_id"] for d in drones] == list(range(1, 301)), "body ids 1..300")
    check(all(d["body_name"] == d["name"] for d in drones), "each body named after its drone")
    check(cfg["leader"] == "uav1", "uav1 leads")
    ips = [d["ip"] for d in drones]
    check(len(set(ips)) == 300, "300 distinct addresses")
    hosts = [tuple(int(b) for b in ip.split(".")) for ip in ips]
    check(all(h[0] == 127 and h[1] == 0 and h[2] in (0, 1) and 11 <= h[3] <= 250 for h in hosts),
          "every address 127.0.{0,1}.11-250")
    check((ips[0], ips[239], ips[240], ips[299]) ==
          ("127.0.0.11", "127.0.0.250", "127.0.1.11", "127.0.1.70"),
          f"uav1, uav240, uav241, uav300 at .0.11, .0.250, .1.11, .1.70 (got {ips[0]}, {ips[239]}, "
          f"{ips[240]}, {ips[299]})")
    r = subprocess.run([os.path.join(BIN, "skeind"), "--check-config", path], capture_output=True,
                       text=True, timeout=60)
    check(r.returncode == 0, f"skeind --check-config accepts it ({(r.stdout + r.stderr).strip()[:300]})")
    r = subprocess.run([os.path.join(BIN, "skein-sim"), "--config", path, "--print-drones"],
                       capture_output=True, text=True, timeout=60)
    check(r.returncode == 0 and json.loads(r.stdout) ==
          [dict(d, serial="") for d in drones], "skein-sim reads the same 300 drones from it")

    r = demo(out, 10)  # up to 240 drones the addresses are the old 127.0.0.(10+i)
    with open(path) as f:
        ten = yaml.safe_load(f)["drones"]
    check(r.returncode == 0 and [d["ip"] for d in ten] == [f"127.0.0.{10 + i}" for i in range(1, 11)],
          "--drones 10: 127.0.0.11..127.0.0.20")

    r = demo(out, 1025)
    check(r.returncode != 0 and "1024" in r.stderr,
          f"--drones 1025 refused with skein-sim's limit ({r.stderr.strip()[-200:]})")
    r = demo(out, 1)
    check(r.returncode != 0 and "at least 2" in r.stderr, "--drones 1 refused")

print(f"{len(failures)} failed" if failures else "all checks passed")
sys.exit(1 if failures else 0)
