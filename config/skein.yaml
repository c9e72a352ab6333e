# Skein: the paper's lab. Three Tello EDUs in station mode on the lab router, a NOKOV system
# streaming VRPN, one leader and two followers. Check a change with:
#     skeind --check-config config/skein.yaml
# Every error names file:line:column, the key path and the rule. Units: metres, seconds, Hz;
# angles are written in degrees (keys ending in _deg) and used in radians.
# Optional keys may be left out: the default is the value shown (see config.hpp).

# The drones. name: used in commands and logs (letters, digits, '_', '-'); ip: the drone's
# address in station mode (it listens on UDP drone_port). The mocap body: body_name is the
# rigid-body name (NatNet: looked up in the server's model definitions; VRPN: the tracker name),
# body_id the NatNet streaming id (bound by id). Give either or both; both: they must agree with
# the definitions, or the drone is reported and cannot take off. Neither: body_name is the
# drone's name (never the position in this list). A body missing from the definitions is
# reported and cannot take off. No two drones may share a name, IP, body_id or body_name.
drones:
  - {name: uav1, ip: 192.168.10.11, body_id: 1, body_name: uav1}
  - {name: uav2, ip: 192.168.10.12, body_id: 2, body_name: uav2}
  - {name: uav3, ip: 192.168.10.13, body_id: 3, body_name: uav3}

# The leader flies the reference trajectory; every other drone is a follower (eq. 1-6).
leader: uav1

# Motion capture. protocol: natnet | vrpn. NOKOV XINGYING streams VRPN (TCP 3883) from its
# casting address; trackers are addressed by the rigid-body names above.
mocap:
  protocol: vrpn
  server_ip: 10.1.1.198       # NOKOV's default casting address
  local_ip: 0.0.0.0           # local address the client binds (0.0.0.0: any)
  vrpn_port: 3883
  command_port: 1510          # NatNet only: server command port
  data_port: 1511             # NatNet only: data port
  multicast: false            # NatNet only: multicast (else unicast)
  multicast_group: 239.255.42.99
  multicast_interface: ""     # NatNet multicast: local interface address ("" = default)
  rate_hz: 120                # expected stream rate (the watchdog compares against it)
  up_axis: z                  # z | y: the mocap world's up axis (NOKOV: z; Motive default: y)

# Tello SDK sockets. All drones are commanded from ONE local port and send state to one port
# (8890, fixed by the firmware); drones are told apart by source IP.
tello:
  local_ip: 0.0.0.0           # local address for the command and state sockets
  command_local_port: 8889    # local port the commands are sent from (replies come back here)
  state_port: 8890            # must differ from command_local_port
  drone_port: 8889            # the drones' command port
  command_timeout_s: 1.0      # reply timeout for ordinary commands, (0, 60]
  takeoff_timeout_s: 20.0     # takeoff/land reply "ok" only when done, (0, 120]
  retries: 3                  # retries of harmless-to-repeat commands, 0..10
  keepalive_s: 5.0            # max silence before a keepalive; < 15 (Tellos auto-land at 15 s)
  # Drones named by serial (drones[].serial, the `sn?` reply) instead of ip are found by sweeping
  # these subnets (CIDR, at most /22 each) with `command` + `sn?` from the command port; no
  # default: without it every drone needs its ip. `skeinctl lab scan` lists who is where, e.g.
  #   drones:
  #     - {name: uav1, serial: 0TQZH79ED00W3D, body_name: uav1}        # found by the sweep
  #     - {name: uav2, ip: 192.168.1.12, serial: 0TQZH79ED00W3E}       # checked by its sn?
  # discovery: [192.168.1.0/24]
  # discovery_interval_s: 10.0  # re-sweep while a serial-only drone is unresolved/lost, [1, 3600]

# The control loop (absolute deadlines).
loop:
  rate_hz: 50                 # (0, 1000]
  align_to_mocap: false       # start each tick right after a mocap frame (rate <= mocap.rate_hz)
  sched_fifo: false           # SCHED_FIFO: needs CAP_SYS_NICE / LimitRTPRIO in the unit
  priority: 50                # SCHED_FIFO priority, 1..99
  frame_spin_us: 0            # with align_to_mocap: spin (no sleep) +-this around the expected
                              # frame, so a halted CPU need not wake for it; <= 2x per tick of
                              # CPU; 0 = sleep only. 0..2000
  rc_chunk: 32                # pipelining: the first 32 drones' rc go to the io thread while
                              # the loop computes the next 64, then 128, ...; 0 = all at once.
                              # 0..1024
  nice: 0                     # -20..19: the mocap receiver's, loop's and io thread's nice under
                              # SCHED_OTHER (their CFS weight; negative needs CAP_SYS_NICE, which
                              # the unit keeps; refused -> a warning, they keep nice 0)
  cpu: -1                     # pin the loop's thread (skein-loop) to this CPU; -1 = not pinned
                              # (a CPU this machine lacks is a config error; a pin the kernel
                              # refuses at start, e.g. outside the unit's cpuset, is a warning)

# The Tello fleet I/O's asio thread (skein-io: sends each tick's rc batch, reads state/replies).
io:
  cpu: -1                     # pin it to this CPU; -1 = not pinned (as loop.cpu)

# PID gains per axis (eq. 10-12), output in Tello rc units. xy acts on the follower's body-frame
# position error in m (eq. 7-9), z on the altitude error in m, yaw on the yaw error in rad.
# Per axis: kp (required), ki, kd >= 0; u_max in (0, 100]; anti_windup: none | clamp |
# conditional | back_calculation | multi_type (the paper's, eq. 11-12); nu in (0, 1): the
# multi_type band nu*u_max; e_max >= 0: the error clamp f of eq. 12; i_max >= 0: clamp's limit on
# |Ki*I| (0: u_max); kb >= 0: back_calculation tracking gain (0: Ki/Kp); d_cutoff_hz >= 0:
# derivative low-pass (0: off; below loop.rate_hz / 2).
control:
  xy:  {kp: 60, ki: 8, kd: 30, u_max: 60, nu: 0.7, e_max: 0.3, anti_windup: multi_type, d_cutoff_hz: 5}
  z:   {kp: 80, ki: 10, kd: 10, u_max: 60, nu: 0.7, e_max: 0.2, anti_windup: multi_type, d_cutoff_hz: 5}
  yaw: {kp: 80, ki: 5, kd: 0, u_max: 50, nu: 0.7, e_max: 0.3, anti_windup: multi_type}
  # The law. leader_feedforward: the slot's velocity and acceleration through each drone's inverse
  # model, rc = (v + tau a)/k per axis; predictor: the feedback acts on the state predicted one
  # delay ahead (core/predictor.hpp). Both false: the paper's law as written. Turn them on after
  # `skeinctl identify` has measured the drones (the nominal model below is a guess for a real
  # Tello: nobody publishes what an rc unit is in m/s).
  leader_feedforward: false
  predictor: false
  tuning: manual              # manual: the gains above | auto: SIMC from each drone's model
  auto_tuning: {closed_loop_s: 0.3, residual_delay_s: 0.02}  # tau_c floor; theta with predictor
  model:                      # the nominal model: k per rc unit (m/s; rad/s yaw), tau_s, delay_s
    x: {k: 0.015, tau_s: 0.4, delay_s: 0.1}
    y: {k: 0.015, tau_s: 0.4, delay_s: 0.1}
    z: {k: 0.010, tau_s: 0.4, delay_s: 0.1}
    yaw: {k: 0.0155, tau_s: 0.15, delay_s: 0.1}
  calibration: /var/lib/skein/calibration.yaml  # skeinctl identify writes it; absent: nominal
  takeoff_altitude_m: 1.0     # formation altitude after takeoff (inside the geofence's z range)
  transition_s: 3.0           # formation-switch transition time (the shortest; s)
  transition_max_speed_mps: 1.0  # longer switches keep every path under this peak speed
  form_up_s: 4.0              # time to form up before the leader starts moving

# Formations, by name. A follower's slot is in the leader's body frame (x forward, y left), in m:
#   slots: {drone: [lx, ly]}  or  [lx, ly, dz]  or  [lx, ly, dz, dyaw_deg]
#          (dz: altitude offset from the leader, m; dyaw_deg: yaw offset from the leader, degrees)
#          or the same as a map: {lx: -0.8, ly: 0.8, dz: 0, dyaw_deg: 0}.
#          Every follower needs a slot; the leader takes none.
#   generate: {shape: v | column | line | triangle, spacing: m}  or  {shape: circle, radius: m}:
#          slots for however many followers there are, in the order of `drones`.
# Every slot stays safety.min_separation_m from the others and from the leader.
formations:
  triangle:                   # Fig. 14a/c: the two followers behind and beside the leader
    slots:
      uav2: [-0.8, 0.8]
      uav3: [-0.8, -0.8]
  column:                     # Fig. 14b: follower 2 (uav3) behind follower 1 (uav2)
    slots:
      uav2: [-0.9, 0.0]
      uav3: [-1.8, 0.0]
  v:
    generate: {shape: v, spacing: 0.9}
default_formation: triangle   # default: the first formation

# Leader reference trajectories, by name. kind: hover | waypoints | circle | figure8.
#   center: [x, y, z] m (hover point / circle and figure-8 centre; z defaults to the takeoff
#   altitude); radius: m (circle; figure-8 half-width); speed: m/s (<= safety.max_speed_mps);
#   waypoints: [[x, y, z], ...] (waypoints kind only); yaw_along_path: face the direction of
#   travel, else hold yaw_deg; ramp_s: speed ramp-in from rest.
# Every point must lie inside the geofence. Default when the section is absent: one hover.
trajectories:
  hover: {kind: hover, center: [0, 0, 1.0], yaw_deg: 0}
  circle: {kind: circle, center: [0, 0, 1.0], radius: 1.0, speed: 0.5, yaw_deg: 0, ramp_s: 2.0}
default_trajectory: hover     # default: the first trajectory

# Safety rules (the supervisor).
safety:
  mocap_hover_timeout_s: 0.3  # a follower's mocap lost this long -> it hovers (rc 0 0 0 0)
  mocap_land_timeout_s: 1.5   # ... this long -> it lands (must exceed the hover timeout)
  leader_hold_timeout_s: 0.3  # leader lost this long -> every drone holds
  leader_land_timeout_s: 2.0  # ... this long -> every drone lands (must exceed the hold timeout)
  geofence_min: [-3.0, -3.0, 0.0]   # world box, m; min < max on each axis
  geofence_max: [3.0, 3.0, 2.5]
  geofence_lookahead_s: 0.5   # "about to leave": position + velocity * lookahead
  min_separation_m: 0.5       # centre to centre, > 0
  battery_floor_pct: 15       # land below this, 0..100
  max_speed_mps: 3.0          # plausibility: faster pose jumps are rejected
  max_tilt_deg: 80            # plausibility: a tilt no Tello can fly, (0, 90]
  link_timeout_s: 3.0         # no state/reply this long -> link lost

# Identity and telemetry checks (core/flight_checks.hpp, the supervisor).
# Staggered takeoff: one drone at a time (the leader, then this file's order); the next takes off
# once the previous one's BODY rose takeoff_rise_m (the sim climbs at 0.5 m/s after 1 s of
# spin-up: ~1.6 s per drone). The body that rose must be the launched drone's: another drone's
# rising (swapped ip or body names, a wrong serial) lands it and refuses the flight, naming the
# pair; so does no body rising in identity_timeout_s while its telemetry (flying, or tof up by
# takeoff_rise_m) says it is up.
# In flight, each drone's mocap against its own state datagram; a disagreement held for
# telemetry_window_s makes it hover (reason telemetry_mismatch) until `land DRONE` or `stop`.
# The tolerances (measured against skein-sim's noise, see config/sim.yaml; a real lab's tof
# reads ~10 cm on the ground and its body's z sits a few cm off the floor: well inside them): 1 mm mocap noise gives the low-passed (0.3) velocity
# at 120 Hz ~0.07 m/s rms per axis; vgx/vgy are whole dm/s (+-0.05 m/s) at 10 Hz, so up to 0.1 s
# stale, which at the sim's 2.5 m/s^2 limit is 0.25 m/s during a gust or a switch's start:
# together under 0.35 m/s -> 0.5. tof is whole cm, h 10 cm steps (not used); the state is up to
# 0.1 s behind the mocap, 0.1 m at a 1 m/s climb -> 0.3 m. The Tello's yaw is whole degrees:
# over a 0.5 s baseline +-0.07 rad/s; a full-stick yaw (1.55 rad/s, tau 0.4 s) changes the rate
# by < 0.4 rad/s within one 0.1 s state period -> 0.5 rad/s. A transient lasts well under the
# 1 s window; a swapped body (two drones' heights, velocities or headings apart) does not.
flight_checks:
  staggered_takeoff: true         # false: every drone takes off at once, no identity check
  takeoff_rise_m: 0.3             # a body has risen this far above where it sat, (0, 5]
  identity_timeout_s: 4.0         # launched, up by its telemetry, no body risen by then, (0, 60]
  telemetry_check: true           # the in-flight comparison
  telemetry_window_s: 1.0         # a disagreement must last this long, (0, 60]
  telemetry_max_age_s: 0.5        # older state is not compared (the stream's 10 Hz: 0.1 s)
  height_tolerance_m: 0.3         # |mocap z - z at start - tof|
  velocity_tolerance_mps: 0.5     # |mocap body-frame xy velocity - (vgx, vgy) * vg_unit_mps|
  vg_unit_mps: 0.1                # one vgx/vgy count: undocumented (drivers read cm/s or dm/s);
                                  # the firmware and skein-sim send dm/s (src/sim/tello_drone.cpp)
  yaw_rate_tolerance_rad_s: 0.5   # |mocap yaw rate - the Tello's own yaw rate|
  yaw_rate_baseline_s: 0.5        # both rates over this long (whole-degree yaw)
# Preflight: the lab checked before every takeoff (`skeinctl preflight`; every `start` runs the
# same checks and is refused while one fails). Every key is optional; shown are the defaults.
preflight:
  battery_margin_pct: 5       # take off at >= safety.battery_floor_pct + this: a Tello drains ~0.1 %/s
                              # in flight, so 5 % is most of a minute before the floor lands it
  floor_tolerance_m: 0.15     # a body on the ground is this close to safety.geofence_min.z: a Tello's
                              # marker set sits 5-10 cm up; more says a table, a hand or the wrong axis
  max_tilt_deg: 10            # level on the floor: a Tello stands within ~3 deg; more is a marker
                              # set knocked askew or a drone on its side, (0, 90]
  min_state_hz: 5             # the firmware sends state at ~10 Hz; half of it lost is a Wi-Fi problem
  max_state_age_s: 1.0        # the last state datagram at most this old (10 periods)
  max_body_age_s: 0.2         # the latest mocap sample at most this old (below
                              # safety.mocap_hover_timeout_s, which would hover it at once)
  mocap_min_rate_ratio: 0.5   # each body at >= this x mocap.rate_hz: half the frames lost is a
                              # network or mocap-software problem, not jitter
  mocap_max_latency_ms: 50    # receive - capture per body: a wired mocap is a few ms; 50 ms is half
                              # the delay the predictor is built for
  settle_s: 3.0               # `start` waits up to this for checks still measuring (a state stream
                              # that just started) before it refuses

# The operator socket (skeinctl). path: absolute, at most 107 bytes. group: may use it besides
# root (empty: root and the daemon's own user only).
control_socket:
  path: /run/skein/skeind.sock
  group: skein

# Flight logs (CSV per flight).
flight_log:
  enabled: true
  directory: /var/lib/skein/flights
  # Each drone's ticks.csv row every N-th loop tick (1-1000; events and timing rows: every
  # tick). A row is ~100 B: at 50 Hz 1000 drones write ~4.9 MB/s at 1, ~1 MB/s at 5.
  tick_every: 1
