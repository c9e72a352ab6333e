#!/usr/bin/python3
"""A Tello client as DJITelloPy is one: it binds UDP ('', 8889) for commands and replies and
('', 8890) for state (djitellopy/tello.py: CONTROL_UDP_PORT 8889, STATE_UDP_PORT 8890, both bound
on every address), sends the SDK's text commands to the drone's port 8889 and takes replies from
it. Run in the client's network namespace (tools/netns-lab exec client ...), the drone at DRONE_IP.

  netns_client.py DRONE_IP

Flies: command, battery?, takeoff, state with h > 0, land. Exits 0 when every step got the
answer the SDK documents, else 1 naming the step. Stdlib only (no pip).
"""
import re
import socket
import sys
import time


def fail(msg):
    print("netns_client: FAIL: " + msg, flush=True)
    sys.exit(1)


def main():
    if len(sys.argv) != 2:
        fail("usage: netns_client.py DRONE_IP")
    drone = (sys.argv[1], 8889)
    cmd = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    state = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        cmd.bind(("", 8889))  # 0.0.0.0:8889, as DJITelloPy does
        state.bind(("", 8890))
    except OSError as e:
        fail("cannot bind 0.0.0.0:8889/8890: %s" % e)
    print("netns_client: bound 0.0.0.0:8889 and 0.0.0.0:8890", flush=True)

    def send(text, timeout_s, tries=3):
        # Real firmware may drop a command sent < ~0.1 s after the previous one: space them, and
        # retry only what is harmless to repeat (here every command of this script).
        for _ in range(tries):
            time.sleep(0.3)
            cmd.sendto(text.encode(), drone)
            cmd.settimeout(timeout_s)
            try:
                while True:
                    data, src = cmd.recvfrom(1024)
                    if src[0] == drone[0]:
                        return data.decode("utf-8", "replace").strip()
            except socket.timeout:
                continue
        fail("no reply to '%s' from %s:8889 after %d tries" % (text, drone[0], tries))

    r = send("command", 2.0)
    if r != "ok":
        fail("'command' answered %r, want 'ok'" % r)
    r = send("battery?", 2.0)
    if not re.fullmatch(r"\d{1,3}", r) or not 0 <= int(r) <= 100:
        fail("'battery?' answered %r, want a percentage" % r)
    print("netns_client: battery %s%%" % r, flush=True)

    t0 = time.monotonic()
    r = send("takeoff", 15.0, tries=1)
    if r != "ok":
        fail("'takeoff' answered %r, want 'ok'" % r)
    print("netns_client: takeoff ok after %.1f s" % (time.monotonic() - t0), flush=True)

    # State queued during the climb is read through; the highest h of the next 2 s counts.
    state.settimeout(0.5)
    h = None
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        try:
            data, src = state.recvfrom(2048)
        except socket.timeout:
            continue
        if src[0] != drone[0]:
            continue
        fields = dict(kv.split(":", 1) for kv in data.decode("ascii", "replace").strip().split(";")
                      if ":" in kv)
        if "h" in fields and "bat" in fields:
            h = max(h or 0, int(fields["h"]))
    if h is None:
        fail("no state datagram from %s on port 8890" % drone[0])
    if h < 50:  # takeoff climbs to about 1 m (the SDK: h in cm)
        fail("state says h:%d cm after takeoff, want >= 50" % h)
    print("netns_client: state on 0.0.0.0:8890, h:%d cm" % h, flush=True)

    r = send("land", 15.0, tries=1)
    if r != "ok":
        fail("'land' answered %r, want 'ok'" % r)
    print("netns_client: landed; PASS", flush=True)


if __name__ == "__main__":
    main()
