#!/bin/bash
# A Tello client that binds 0.0.0.0:8889 (as DJITelloPy does) against skein-sim, by the README's
# recipe: tools/netns-lab puts the sim and the client in two network namespaces joined by a veth
# pair (10.231.0.1/30 sim side, 10.231.0.2/30 client side); the sim's one drone is 10.231.0.1.
#   netns_client.sh SKEIN_SIM_BINARY
# Exit 0 pass, 1 fail (with the reason), 77 skipped: only when SKEIN_NO_NETNS=1 is set.
set -uo pipefail

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
SIM=${1:?usage: netns_client.sh SKEIN_SIM_BINARY}
LAB="$ROOT/tools/netns-lab"
export SKEIN_NETNS="sknt$$"  # a prefix of this run's own: never touches a user's lab
export SKEIN_NETNS_SIM_IP=10.231.0.1 SKEIN_NETNS_CLIENT_IP=10.231.0.2

if [[ ${SKEIN_NO_NETNS:-0} == 1 ]]; then
  echo "netns_client: SKIPPED (SKEIN_NO_NETNS=1)"
  exit 77
fi

TMP=$(mktemp -d)
SIM_PID=""
cleanup() {
  if [[ -n $SIM_PID ]]; then
    kill "$SIM_PID" 2> /dev/null
    wait "$SIM_PID" 2> /dev/null
  fi
  "$LAB" down
  rm -rf "$TMP"
}
trap cleanup EXIT

if ! "$LAB" up; then
  echo "netns_client: FAIL: cannot create the network namespaces (needs root and iproute2;" \
    "set SKEIN_NO_NETNS=1 to skip this test where namespaces are not allowed)" >&2
  exit 1
fi

# The lab's config with one drone at the sim-side veth address; mocap and the fault endpoint stay
# on the sim namespace's own loopback.
/usr/bin/python3 - "$ROOT/config/sim.yaml" "$TMP/netns.yaml" << 'EOF' || exit 1
import sys, yaml
cfg = yaml.safe_load(open(sys.argv[1]))
cfg["drones"] = [{"name": "uav1", "ip": "10.231.0.1", "body_id": 1, "body_name": "uav1"}]
cfg["leader"] = "uav1"
cfg["formations"] = {"v": {"generate": {"shape": "v", "spacing": 0.9}}}
cfg["default_formation"] = "v"
yaml.safe_dump(cfg, open(sys.argv[2], "w"))
EOF

"$LAB" exec sim "$SIM" --config "$TMP/netns.yaml" > "$TMP/sim.log" 2>&1 &
SIM_PID=$!
# Until the drone's socket is bound in the sim's namespace (or the sim has died).
for _ in $(seq 100); do
  if "$LAB" exec sim ss -Hlun "src 10.231.0.1:8889" 2> /dev/null | grep -q 8889; then break; fi
  if ! kill -0 "$SIM_PID" 2> /dev/null; then
    echo "netns_client: FAIL: skein-sim exited:" >&2
    cat "$TMP/sim.log" >&2
    exit 1
  fi
  sleep 0.1
done

"$LAB" exec client /usr/bin/python3 "$ROOT/tests/integration/netns_client.py" 10.231.0.1
rc=$?
if [[ $rc -ne 0 ]]; then
  echo "--- skein-sim log ---" >&2
  cat "$TMP/sim.log" >&2
  exit 1
fi
echo "netns_client: PASS"
