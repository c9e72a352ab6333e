#!/usr/bin/env bash
# The system test (ctest label `system`): the amd64 package installed into a throwaway Debian 12
# tree, then that tree booted with systemd as PID 1 (systemd-nspawn) and skeind.service flown
# against skein-sim inside it, with the unit exactly as the package ships it.
#
#   tests/system/package_systemd.sh SOURCE_DIR BUILD_DIR
#
# The package: BUILD_DIR/skein_<version>_amd64.deb, made by tools/package when missing or older
# than BUILD_DIR/bin. The base tree (debootstrap minbase + systemd, systemd-sysv, dbus, procps and
# the runtime libraries the package Depends on, from the mirror apt already uses, read from
# /etc/apt/sources* now) is built once per build dir in BUILD_DIR/system/base and reused; each run
# copies it to BUILD_DIR/system/tree. The container has a private network (its own loopback
# only): skein-sim's lab ports never meet the host's, and nothing it sends can leave it.
#
# Checked: the package installs (dpkg -i, its maintainer scripts: the skein user and group) and
# `skeind --check-config /etc/skein/skein.yaml` passes in the tree; booted:
#   - skeind.service reaches active through READY=1 (Type=notify, its STATUS= text);
#   - the control socket in the RuntimeDirectory, group skein; `skeinctl status` works for a
#     non-root member of group skein and is refused for a user outside it;
#   - the drones link and the mocap streams through IPAddressDeny=any + IPAddressAllow (lab on
#     127.0.0.0/8), the IP firewall is on (a loopback probe: a unit denied everything cannot
#     send, one allowed localhost can), and the journal never says "does not support BPF/cgroup
#     firewalling";
#   - `systemctl reload` re-reads the config (a trajectory added becomes flyable), a broken one is
#     refused with file:line:col in the journal while the fleet keeps flying on the old one;
#   - the loop thread runs SCHED_FIFO with CAP_SYS_NICE the only capability;
#   - `systemctl stop` mid-flight lands every drone (the sim's ground truth) before the process
#     exits, within TimeoutStopSec; the flight log is in the StateDirectory, owned by skein;
#   - with a test drop-in that only adds --debug-allow-stall (the sandbox untouched), SIGUSR1
#     stalls the loop, the watchdog kills and restarts skeind, and the restarted daemon holds
#     the airborne drones (reason stray) and lands them;
#   - the journal has each log line once, at its level, without a timestamp of skeind's own.
# Exit 77 (ctest SKIP_RETURN_CODE), with the reason printed, only where the container cannot
# start (the tools missing, debootstrap or the boot failing).
set -uo pipefail
src=$(cd "$1" && pwd)
build=$(cd "$2" && pwd)
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; failed=1; }
failed=0
t0=$(date +%s)
lap=$t0
timing() {  # the time each phase took (the CI budget is counted in these)
  local now; now=$(date +%s)
  echo "=== [time] $1: $((now - lap)) s"
  lap=$now
}
[ "$(id -u)" -eq 0 ] || skip "needs root (debootstrap, chroot, systemd-nspawn)"
for t in debootstrap systemd-nspawn nsenter chroot python3; do
  command -v "$t" >/dev/null || skip "$t not installed (tools/setup installs it)"
done

# ---- the package -------------------------------------------------------------------------
version=$(sed -n 's/^project(skein VERSION \([0-9.]*\).*/\1/p' "$src/CMakeLists.txt")
deb=$build/skein_${version}_amd64.deb
if [ ! -f "$deb" ] || [ -n "$(find "$build/bin/skeind" "$build/bin/skeinctl" "$build/bin/skein-sim" \
  "$src/systemd/skeind.service" "$src/config/skein.yaml" "$src/tools/package" -newer "$deb")" ]; then
  "$src/tools/package" --arch amd64 --build-dir "$build" --out "$build" >"$build/package.log" 2>&1 ||
    { cat "$build/package.log"; echo "FAIL: tools/package"; exit 1; }
fi
echo "package: $deb ($(du -h "$deb" | cut -f1))"
timing package

# ---- the base tree, once per build dir ----------------------------------------------------
# The mirror apt uses for this release (one-line .list or deb822 .sources): never written down.
suite=$(. /etc/os-release && echo "${VERSION_CODENAME:-bookworm}")
mirror_from_apt() {
  local f
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [ -f "$f" ] || continue
    awk -v s="$suite" '$1 == "deb" { i = 2; if ($2 ~ /^\[/) { while ($i !~ /\]$/) i++; i++ }
                                      if ($(i + 1) == s) { print $i; exit } }' "$f"
  done
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    awk -v s="$suite" 'BEGIN { RS = ""; FS = "\n" }
      { uris = ""; suites = ""; types = ""; on = 1
        for (k = 1; k <= NF; k++) {
          l = $k
          if (l ~ /^URIs:/) { sub(/^URIs:[ \t]*/, "", l); uris = l }
          if (l ~ /^Suites:/) { sub(/^Suites:[ \t]*/, "", l); suites = " " l " " }
          if (l ~ /^Types:/) { sub(/^Types:[ \t]*/, "", l); types = " " l " " }
          if (l ~ /^Enabled:[ \t]*no/) on = 0
        }
        if (on && index(types, " deb ") && index(suites, " " s " ")) { split(uris, u, " "); print u[1]; exit } }' "$f"
  done
}
mirror=$(mirror_from_apt | head -1)
[ -n "$mirror" ] || skip "no '$suite' mirror in /etc/apt/sources* for debootstrap"
# The runtime libraries the package Depends on (first alternative, no version), and what the
# boot and the test need.
# A virtual name (libspdlog1.10-fmt9) becomes the installed package that provides it.
real_package() {
  if dpkg-query -W -f='${Status}\n' "$1" 2>/dev/null | grep -q 'ok installed'; then
    echo "$1"
    return
  fi
  dpkg-query -W -f='${Package}\t${Provides}\n' | awk -F'\t' -v n="$1" '
    { k = split($2, p, ","); for (i = 1; i <= k; i++) { sub(/^ +/, "", p[i]); sub(/ .*/, "", p[i])
                                                      if (p[i] == n) { print $1; exit } } }'
}
libs=$(dpkg-deb -f "$deb" Depends | tr ',' '\n' | sed 's/|.*//; s/(.*)//; s/ //g' | grep -v '^$' |
  while read -r d; do real_package "$d"; done | sort -u | paste -sd, -)
include="systemd-sysv,dbus,procps,$libs"
sysdir=$build/system
base=$sysdir/base
stamp="$suite $mirror $include"
if [ ! -f "$sysdir/base.stamp" ] || [ "$(cat "$sysdir/base.stamp")" != "$stamp" ]; then
  echo "debootstrap: --variant=minbase --include=$include $suite from $mirror"
  rm -rf "$base" "$sysdir/base.tmp" "$sysdir/base.stamp"
  mkdir -p "$sysdir"
  if ! debootstrap --variant=minbase --include="$include" "$suite" "$sysdir/base.tmp" "$mirror" \
    >"$sysdir/debootstrap.log" 2>&1; then
    tail -20 "$sysdir/debootstrap.log"
    skip "debootstrap failed (log: $sysdir/debootstrap.log)"
  fi
  rm -rf "$sysdir/base.tmp/var/cache/apt/archives/"*.deb
  mv "$sysdir/base.tmp" "$base"
  echo "$stamp" >"$sysdir/base.stamp"
  timing "debootstrap (once per build dir)"
else
  echo "debootstrap: reusing $base"
fi

# ---- a throwaway tree with the package installed -------------------------------------------
tree=$sysdir/tree
name=skein-sys-$$
nspawn_pid=""
cleanup() {
  if [ -n "$nspawn_pid" ] && kill -0 "$nspawn_pid" 2>/dev/null; then
    [ -n "${leader:-}" ] && nsenter -t "$leader" -a systemctl poweroff >/dev/null 2>&1
    for _ in $(seq 1 100); do kill -0 "$nspawn_pid" 2>/dev/null || break; sleep 0.1; done
    kill -0 "$nspawn_pid" 2>/dev/null && kill -TERM "$nspawn_pid"
    wait "$nspawn_pid" 2>/dev/null
  fi
  rm -rf "/run/systemd/nspawn/propagate/$name"
  # A passed run's tree goes (200 MB); a failed one's stays for a look, until the next run.
  [ "${passed:-0}" = 1 ] && rm -rf "$tree"
}
trap cleanup EXIT
rm -rf "$tree"
cp -a "$base" "$tree"
cp "$deb" "$tree/tmp/skein.deb"
mount -t proc proc "$tree/proc"
chroot "$tree" dpkg -i /tmp/skein.deb >"$sysdir/dpkg.log" 2>&1
dpkg_rc=$?
umount "$tree/proc"
if [ $dpkg_rc -ne 0 ]; then
  cat "$sysdir/dpkg.log"
  echo "FAIL: dpkg -i of the package into the tree"
  exit 1
fi
in_tree() { chroot "$tree" "$@"; }
out=$(in_tree skeind --check-config /etc/skein/skein.yaml 2>&1) ||
  fail "skeind --check-config /etc/skein/skein.yaml in the tree: $out"
echo "check-config in the tree: $out" | tail -1
in_tree getent passwd skein | grep -q ':/var/lib/skein:/usr/sbin/nologin$' ||
  fail "no system user skein (sysusers.d): $(in_tree getent passwd skein)"
in_tree dpkg-query -W -f='${Conffiles}\n' skein | grep -q '/etc/skein/skein.yaml' ||
  fail "/etc/skein/skein.yaml is not a conffile"
cmp -s "$src/systemd/skeind.service" "$tree/lib/systemd/system/skeind.service" ||
  fail "the installed unit differs from systemd/skeind.service"
[ "$(in_tree stat -c %U:%G:%a /var/lib/skein)" = skein:skein:750 ] ||
  fail "tmpfiles.d did not make /var/lib/skein skein:skein 0750: $(in_tree stat -c %U:%G:%a /var/lib/skein)"
grep -q 'Creating user .skein' "$sysdir/dpkg.log" || fail "postinst did not create the user"
grep -qi 'error\|not mounted' "$sysdir/dpkg.log" && fail "dpkg -i: $(cat "$sysdir/dpkg.log")"
# An operator in group skein, and a user outside it.
in_tree useradd --create-home --groups skein op
in_tree useradd --create-home outsider
# The lab: config/sim.yaml (the integration tests' lab) with the packaged paths, SCHED_FIFO on,
# the ideal firmware (a 2.6 s takeoff: CI time). skein-sim reads the same file.
python3 - "$src/config/sim.yaml" "$tree/etc/skein/skein.yaml" <<'EOF'
import re, sys
y = open(sys.argv[1]).read()
def sub(pat, rep):
    global y
    y, n = re.subn(pat, rep, y, count=1, flags=re.M)
    assert n == 1, pat
sub(r'^  path: /tmp/skein-sim/skeind.sock$', '  path: /run/skein/skeind.sock')
sub(r'^  group: ""$', '  group: skein')
sub(r'^  directory: /tmp/skein-sim/flights$', '  directory: /var/lib/skein/flights')
sub(r'^  calibration: /tmp/skein-sim/calibration.yaml', '  calibration: /var/lib/skein/calibration.yaml')
sub(r'^  sched_fifo: false', '  sched_fifo: true ')
sub(r'^  firmware: realistic', '  firmware: ideal')
open(sys.argv[2], 'w').write(y)
EOF
cp "$tree/etc/skein/skein.yaml" "$tree/root/sim.yaml"
out=$(in_tree skeind --check-config /etc/skein/skein.yaml 2>&1) || { echo "$out"; exit 1; }
timing "copy tree, install, check-config"

# ---- boot ----------------------------------------------------------------------------------
# --rlimit=RLIMIT_MEMLOCK=infinity: the container's PID 1 has no CAP_SYS_RESOURCE (nspawn drops
# it), so it cannot raise the 8 MiB hard limit it inherits, and systemd clamps the unit's
# LimitMEMLOCK=infinity to it (mlockall then fails); a real PID 1 raises it. nspawn can lift it
# only where this machine has CAP_SYS_RESOURCE itself (the mlockall check below says which).
systemd-nspawn -q -D "$tree" -b -M "$name" --register=no --keep-unit --console=pipe \
  --system-call-filter=bpf --private-network --rlimit=RLIMIT_MEMLOCK=infinity \
  >"$sysdir/boot.log" 2>&1 </dev/null &
nspawn_pid=$!
leader=""
for _ in $(seq 1 100); do
  # The guest's PID 1: the nspawn process's child once it is systemd (first it is nspawn's own).
  leader=$(cat "/proc/$nspawn_pid/task/$nspawn_pid/children" 2>/dev/null | awk '{print $1}')
  [ -n "$leader" ] && [ "$(cat "/proc/$leader/comm" 2>/dev/null)" = systemd ] && break
  leader=""
  kill -0 "$nspawn_pid" 2>/dev/null || break
  sleep 0.1
done
[ -n "$leader" ] || { cat "$sysdir/boot.log"; skip "systemd-nspawn did not start the container"; }
run() { nsenter -t "$leader" -a "$@"; }
# PID 1's bus comes up a moment after it starts.
for _ in $(seq 1 100); do
  booted=$(timeout 60 nsenter -t "$leader" -a systemctl is-system-running --wait 2>&1)
  case $booted in *"Failed to connect to bus"*) sleep 0.1 ;; *) break ;; esac
done
case $booted in
  running) ;;
  degraded) echo "boot: degraded: $(run systemctl --failed --no-legend --plain | tr '\n' ';')" ;;
  *) tail -20 "$sysdir/boot.log"; skip "the container's systemd did not come up ($booted)" ;;
esac
timing "boot (systemd in the container: $booted)"

journal() { run journalctl -q --no-pager "$@"; }
# skeinctl --json status as a user, as JSON on stdout ({} if none).
status_as() { run runuser -u "$1" -- skeinctl --json status 2>/dev/null || true; }
# jq-less JSON probes: py EXPR with `s` the status object.
py() {
  python3 -c 'import json,sys
try:
    j = json.loads(sys.stdin.read()); s = j.get("status", j)
except Exception:
    s = {}
print(eval(sys.argv[1]))' "$1"
}
wait_for() {  # seconds, then a shell condition
  local until=$(($(date +%s) + $1)); shift
  while [ "$(date +%s)" -lt "$until" ]; do
    if eval "$*"; then return 0; fi
    sleep 0.25
  done
  return 1
}
state() { status_as op | py 's.get("state", "")'; }
linked() {
  status_as op | py 'len(s.get("drones", [])) == 3 and all(d.get("link") == "ok" and 0 <= d.get("mocap_age_ms", -1) <= 200 for d in s["drones"])'
}
# Prints a Python expression over `last` (each drone's last ground-truth row, its fields split).
gt_last() {
  run cat /root/gt.csv 2>/dev/null | python3 -c 'import sys
last = {}
for line in sys.stdin.read().split("\n")[1:-1]:
    f = line.split(",")
    if len(f) == 10: last[f[1]] = f
print('"$1"')'
}
# Every drone's last ground-truth row: motor landed and on the floor.
gt_all_landed() {
  gt_last 'len(last) == 3 and all(f[9] == "landed" and float(f[4]) <= 0.05 for f in last.values())'
}
gt_airborne() {
  gt_last 'sum(float(f[4]) > 0.5 for f in last.values())'
}
# (the last piece of the ground truth may be a row half written: split("\n")[1:-1] drops it)
prop() { run systemctl show skeind -p "$1" --value; }

# ---- skein-sim on the container's loopback, as a transient unit --------------------------
run systemd-run -q --unit=skein-sim /usr/bin/skein-sim --config /root/sim.yaml \
  --ground-truth /root/gt.csv ||
  fail "systemd-run skein-sim"
wait_for 30 'journal -u skein-sim -o cat | grep -q "skein-sim ready"' ||
  { journal -u skein-sim -o cat | tail; fail "skein-sim not ready"; exit 1; }
timing "skein-sim up"

# ---- the unit as shipped: READY=1 ----------------------------------------------------------
run systemctl start skeind || fail "systemctl start skeind: $(journal -u skeind -o cat | tail -5)"
[ "$(prop ActiveState)/$(prop SubState)" = active/running ] ||
  fail "skeind not active: $(prop ActiveState)/$(prop SubState)"
[ "$(prop Type)" = notify ] || fail "Type is $(prop Type)"
[ -n "$(prop StatusText)" ] || fail "no STATUS= text from skeind"
echo "skeind active (Type=notify), STATUS=$(prop StatusText)"
timing "skeind.service active (READY=1)"
pid1=$(prop MainPID)

# ---- RuntimeDirectory, the socket's group, who may use it -------------------------------------
[ "$(run stat -c %U:%G:%a /run/skein)" = skein:skein:750 ] ||
  fail "/run/skein is $(run stat -c %U:%G:%a /run/skein)"
sock=$(run stat -c %F:%U:%G /run/skein/skeind.sock 2>&1)
[ "$sock" = socket:skein:skein ] || fail "/run/skein/skeind.sock: $sock"
wait_for 30 '[ "$(linked)" = True ]' ||
  fail "drones not linked through the IP allow-list: $(status_as op)"
out=$(run runuser -u op -- skeinctl status 2>&1) || fail "skeinctl status as op (group skein): $out"
echo "$out" | head -3
out=$(run runuser -u outsider -- skeinctl status 2>&1)
rc=$?
[ $rc -ne 0 ] || fail "skeinctl status as outsider was not refused: $out"
echo "outsider: exit $rc: $out"
[ -n "$(prop IPAddressDeny)" ] || fail "IPAddressDeny not in effect"
# The IP allow-list is a cgroup BPF program: without nspawn's --system-call-filter=bpf it is
# silently off, and here (systemd 252) nothing says so in the journal. So probe it on loopback:
# a unit denied everything cannot send to 127.0.0.1, one allowed localhost can.
probe='exec 3>/dev/udp/127.0.0.1/9 && echo probe >&3'
run systemd-run -q --wait --pipe -p IPAddressDeny=any bash -c "$probe" 2>/dev/null &&
  fail "a unit with IPAddressDeny=any sent to 127.0.0.1: the BPF IP firewall is off"
run systemd-run -q --wait --pipe -p IPAddressDeny=any -p IPAddressAllow=localhost \
  bash -c "$probe" || fail "a unit allowed localhost could not send to 127.0.0.1"
caps=$(run awk '/^CapEff|^CapBnd/ {print $2}' "/proc/$pid1/status" | sort -u | tr '\n' ' ')
[ "$caps" = "0000000000800000 " ] || fail "capabilities (CapEff, CapBnd) are $caps, not CAP_SYS_NICE alone"
timing "socket, operator and outsider, allow-list"

# ---- reload: a new trajectory, accepted; then a broken file refused while flying ----------------
cfg=$tree/etc/skein/skein.yaml
good=$(cat "$cfg")
out=$(run runuser -u op -- skeinctl start --trajectory hover2 2>&1) &&
  fail "start --trajectory hover2 accepted before the reload"
sed -i 's/^default_trajectory: hover /  hover2: {kind: hover, center: [0.2, 0, 1.0], yaw_deg: 0}\ndefault_trajectory: hover /' "$cfg"
grep -q "hover2" "$cfg" || fail "could not add hover2 to the config"
n=$(journal -u skeind -o cat | wc -l)
run systemctl reload skeind || fail "systemctl reload skeind"
wait_for 5 'journal -u skeind -o cat | tail -n +$((n + 1)) | grep -q "skeind: reloaded"' ||
  fail "no 'skeind: reloaded' line in the journal"
echo "reload: $(journal -u skeind -o cat | tail -n +$((n + 1)) | grep 'skeind: reloaded')"
out=$(run runuser -u op -- skeinctl start --trajectory hover2 2>&1) ||
  fail "start --trajectory hover2 refused after the reload: $out"
wait_for 60 '[ "$(state)" = flying ]' || fail "not flying: $(state)"
timing "reload accepted, takeoff to flying"
printf '%s\nloop: {rate_hz: -5}\n' "$good" >"$cfg"
n=$(journal -u skeind -o cat | wc -l)
run systemctl reload skeind || fail "systemctl reload (broken file) failed as a command"
wait_for 5 'journal -u skeind -o cat | tail -n +$((n + 1)) | grep -Eq "skein\.yaml:[0-9]+:[0-9]+"' ||
  fail "the broken config's file:line:col is not in the journal"
echo "broken reload: $(journal -u skeind -o cat | tail -n +$((n + 1)) | grep -E 'refused|skein\.yaml:[0-9]+' | head -3 | tr '\n' ' ')"
sleep 1
[ "$(state)" = flying ] && [ "$(prop MainPID)" = "$pid1" ] ||
  fail "after the broken reload: state $(state), MainPID $(prop MainPID) (was $pid1)"
printf '%s\n' "$good" >"$cfg"
timing "broken reload refused"

# ---- SCHED_FIFO, flight log in the StateDirectory ---------------------------------------------
fifo=$(run ps -L -o cls=,rtprio= -p "$pid1" | awk '$1 == "FF"' | head -1)
[ -n "$fifo" ] || fail "no SCHED_FIFO thread in skeind: $(run ps -L -o tid,cls,rtprio,comm -p "$pid1")"
journal -u skeind -o cat | grep -q "loop: SCHED_FIFO priority 50" ||
  fail "no 'loop: SCHED_FIFO priority 50' line: $(journal -u skeind -o cat | grep -i sched)"
echo "SCHED_FIFO thread: $fifo"

# ---- systemctl stop mid-flight lands everyone before the process exits ------------------------
[ "$(gt_airborne)" = 3 ] || fail "not all 3 drones airborne before stop: $(gt_airborne)"
run systemctl stop skeind || fail "systemctl stop skeind"
# The sim flushes its ground truth every 0.25 s: read it once it has, and compare each drone's
# touchdown (sim time) with the process's exit, on the sim's clock: sim time 0 = its ready line
# (CLOCK_MONOTONIC, shared with the host; the two differ by a few ms: 0.05 s of slack).
wait_for 3 '[ "$(gt_all_landed)" = True ]' || fail "drones not all landed after systemctl stop"
# The exit: skeind's last line ("skeind: stopped", written just before it returns from main).
first_line_us() {  # unit, message start: the journal's CLOCK_MONOTONIC time of its first entry
  journal -u "$1" -o json | python3 -c 'import json,sys
for l in sys.stdin:
    e = json.loads(l)
    if str(e.get("MESSAGE", "")).startswith(sys.argv[1]): print(e["__MONOTONIC_TIMESTAMP"]); break' "$2"
}
exit_us=$(first_line_us skeind "[skeind] skeind: stopped")
ready_us=$(first_line_us skein-sim "skein-sim ready")
[ -n "$exit_us" ] || { fail "no 'skeind: stopped' line: killed before it finished"; exit_us=0; }
landed_at_exit=$(run cat /root/gt.csv | python3 -c 'import sys
exit_t = (int(sys.argv[1]) - int(sys.argv[2])) * 1e-6
down = {}
for line in sys.stdin.read().split("\n")[1:-1]:
    f = line.split(",")
    if len(f) != 10: continue
    if f[9] == "landed" and float(f[4]) <= 0.05:
        down.setdefault(f[1], float(f[0]))
    else:
        down.pop(f[1], None)
late = {d: t for d, t in down.items() if t > exit_t + 0.05}
print("True" if len(down) == 3 and not late else "False",
      "exit at sim t %.2f s, touchdowns %s" % (exit_t, {d: round(t, 2) for d, t in sorted(down.items())}))' \
  "$exit_us" "$ready_us")
[ "${landed_at_exit%% *}" = True ] || fail "drones not all landed when skeind exited: $landed_at_exit"
[ "$(prop Result)" = success ] || fail "stop: Result=$(prop Result)"
journal -u skeind -o cat | grep -qi "timed out" && fail "the stop timed out (SIGKILL)"
flight=$(run sh -c 'ls -d /var/lib/skein/flights/*/ | tail -1')
[ -n "$flight" ] && run test -s "${flight}ticks.csv" || fail "no flight log in /var/lib/skein/flights"
[ "$(run stat -c %U "${flight}ticks.csv")" = skein ] || fail "flight log not owned by skein"
echo "stop: landed at exit: $landed_at_exit; flight log ${flight}"
timing "systemctl stop mid-flight, all landed"

# ---- watchdog: a test drop-in adds --debug-allow-stall, nothing else -------------------------
run mkdir -p /etc/systemd/system/skeind.service.d
printf '%s\n' '[Service]' 'ExecStart=' \
  'ExecStart=/usr/bin/skeind --config /etc/skein/skein.yaml --debug-allow-stall' |
  run tee /etc/systemd/system/skeind.service.d/test-stall.conf >/dev/null
run systemctl daemon-reload
run systemctl start skeind || fail "start with the stall drop-in"
wait_for 30 '[ "$(linked)" = True ]' || fail "not linked after restart"
run runuser -u op -- skeinctl start >/dev/null 2>&1 || fail "start (watchdog flight)"
wait_for 60 '[ "$(state)" = flying ]' || fail "watchdog flight not flying: $(state)"
pid2=$(prop MainPID)
# shellcheck disable=SC2034  # read inside wait_for's condition
restarts=$(prop NRestarts)
timing "takeoff to flying (stall drop-in)"
run systemctl kill -s SIGUSR1 --kill-who=main skeind
wait_for 15 '[ "$(prop NRestarts)" -gt "$restarts" ] && [ "$(prop ActiveState)" = active ]' ||
  fail "no watchdog restart: NRestarts $(prop NRestarts), $(prop ActiveState)"
wait_for 5 'journal -u skeind -o cat | grep -q "Watchdog timeout"' ||
  fail "no 'Watchdog timeout' in the journal"
[ "$(prop MainPID)" != "$pid2" ] || fail "MainPID unchanged after the watchdog"
timing "stall to watchdog restart"
held=False
wait_for 10 '[ "$(status_as op | py "any(d.get(\"reason\") == \"stray\" for d in s.get(\"drones\", []))")" = True ] && held=True' ||
  fail "the restarted daemon did not hold the airborne drones (stray): $(status_as op)"
wait_for 20 '[ "$(gt_all_landed)" = True ]' || fail "the restarted daemon did not land the drones"
echo "watchdog: restarted (NRestarts $(prop NRestarts)), held as strays: $held, all landed"
timing "restarted daemon lands the strays"
run rm -f /etc/systemd/system/skeind.service.d/test-stall.conf
run systemctl daemon-reload

# ---- the journal ------------------------------------------------------------------------------
journal -b | grep -q "does not support BPF/cgroup firewalling" &&
  fail "the journal says the IP allow-list is off: $(journal -b | grep 'BPF/cgroup' | head -1)"
log=$(journal -u skeind -o cat _COMM=skeind)
echo "$log" | grep -Eq '^\[?[0-9]{4}-[0-9]{2}-[0-9]{2}[ T][0-9]{2}:[0-9]{2}' &&
  fail "skeind's own timestamps in the journal: $(echo "$log" | grep -E '^\[?[0-9]{4}-' | head -1)"
echo "$log" | grep -q '^<[0-7]>' && fail "a <N> priority prefix not consumed by journald"
starts=$(echo "$log" | grep -c "loop: SCHED_FIFO priority 50")
[ "$starts" = 3 ] || fail "'loop: SCHED_FIFO priority 50' $starts times in the journal for 3 starts"
# mlockall needs the unit's LimitMEMLOCK=infinity, which the container's PID 1 can grant only when
# this machine can (CAP_SYS_RESOURCE or an unlimited hard limit: not on every CI machine).
if sh -c 'prlimit --pid $$ --memlock=unlimited:unlimited' 2>/dev/null; then
  echo "$log" | grep -q "mlockall failed" && fail "mlockall failed under LimitMEMLOCK=infinity"
else
  echo "mlockall: not checked: this machine's hard RLIMIT_MEMLOCK is $(ulimit -Hl) KiB and it" \
    "cannot raise it (no CAP_SYS_RESOURCE), so neither can the container's systemd"
fi
prio=$(journal -u skeind -o json _COMM=skeind | python3 -c 'import json,sys
for l in sys.stdin:
    e = json.loads(l)
    if "debug stall" in str(e.get("MESSAGE", "")): print(e.get("PRIORITY")); break')
[ "$prio" = 4 ] || fail "the debug-stall warning has journal PRIORITY '$prio', not 4"
echo "journal: no BPF warning, no own timestamps, 3 starts logged once each, warning at priority 4"
timing "journal checks"

echo "=== [time] system test total: $(($(date +%s) - t0)) s"
if [ $failed -ne 0 ]; then
  echo "--- skeind journal (tail)"
  journal -u skeind -o short-monotonic | tail -40
  exit 1
fi
passed=1
echo "PASS"
