# Skein: the SIMULATED lab (skein-sim). skeind reads the shared sections exactly as for the real lab
# (config/skein.yaml); skein-sim reads the same file plus the `sim:` section at the end.
#     skein-sim --config config/sim.yaml          # then: skeind --config config/sim.yaml
# Every address here is loopback: each simulated Tello owns 127.0.0.N:8889 (station mode on one
# host), the simulated mocap serves from 127.0.0.2, the daemon commands from 127.0.0.1:9889.

# The drones. name: used in commands and logs (letters, digits, '_', '-'); ip: the drone's
# address in station mode (it listens on UDP drone_port). The mocap body: body_name is the
# rigid-body name (NatNet: looked up in the server's model definitions; VRPN: the tracker name),
# body_id the NatNet streaming id (bound by id). Give either or both; both: they must agree with
# the definitions, or the drone is reported and cannot take off. Neither: body_name is the
# drone's name (never the position in this list). A body missing from the definitions is
# reported and cannot take off. No two drones may share a name, IP, body_id or body_name.
drones:
  - {name: uav1, ip: 127.0.0.11, body_id: 1, body_name: uav1}
  - {name: uav2, ip: 127.0.0.12, body_id: 2, body_name: uav2}
  - {name: uav3, ip: 127.0.0.13, body_id: 3, body_name: uav3}

# The leader flies the reference trajectory; every other drone is a follower (eq. 1-6).
leader: uav1

# Motion capture. protocol: natnet | vrpn. The sim serves NatNet (UDP 1510/1511) and VRPN (TCP 3883)
# from server_ip; bodies are addressed by the rigid-body ids/names above.
mocap:
  protocol: natnet            # skein-sim serves this one (override: skein-sim --mocap vrpn)
  server_ip: 127.0.0.2        # the simulated mocap server's address
  local_ip: 127.0.0.1          # local address the client binds (0.0.0.0: any)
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
  local_ip: 127.0.0.1         # local address for the command and state sockets
  command_local_port: 9889    # NOT 8889: that would clash with the simulated drones' ports
  state_port: 8890            # must differ from command_local_port
  drone_port: 8889            # the drones' command port
  command_timeout_s: 1.0      # reply timeout for ordinary commands, (0, 60]
  takeoff_timeout_s: 20.0     # takeoff/land reply "ok" only when done, (0, 120]
  retries: 3                  # retries of harmless-to-repeat commands, 0..10
  keepalive_s: 5.0            # max silence before a keepalive; < 15 (Tellos auto-land at 15 s)
  # discovery: [127.0.0.0/24]   # sweep for drones named by serial alone (skeinctl lab scan
  #                             # --subnet 127.0.0.0/24 lists the sim's: 0TQZKSIM000001..)
  # discovery_interval_s: 10.0  # re-sweep while one is unresolved or lost on the ground

# The control loop (absolute deadlines).
loop:
  rate_hz: 50                 # (0, 1000]
  align_to_mocap: true        # start each tick right after a mocap frame (rate <= mocap.rate_hz)
  sched_fifo: false           # SCHED_FIFO: needs CAP_SYS_NICE / LimitRTPRIO in the unit
  priority: 50                # SCHED_FIFO priority, 1..99

# PID gains per axis (eq. 10-12), output in Tello rc units. xy acts on the follower's body-frame
# position error in m (eq. 7-9), z on the altitude error in m, yaw on the yaw error in rad.
# Per axis: kp (required), ki, kd >= 0; u_max in (0, 100]; anti_windup: none | clamp |
# conditional | back_calculation | multi_type (the paper's, eq. 11-12); nu in (0, 1): the
# multi_type band nu*u_max; e_max >= 0: the error clamp f of eq. 12; i_max >= 0: clamp's limit on
# |Ki*I| (0: u_max); kb >= 0: back_calculation tracking gain (0: Ki/Kp); d_cutoff_hz >= 0:
# derivative low-pass (0: off; below loop.rate_hz / 2).
# Tuning: `tuning: auto` derives kp, ki, kd per drone and axis from its model by SIMC
# (core/tuning.hpp: Kc = 1/(k (tau_c + theta)), tau_I = 4 (tau_c + theta), tau_D = tau; theta = the
# delay the feedback still sees, tau_c = max(theta, auto_tuning.closed_loop_s)); the other keys
# (u_max, nu, e_max, anti_windup, d_cutoff_hz) stay as written. `tuning: manual` flies the gains as
# written: kp 120 rc/m = 1.8 m/s per m of error, kd 60 (filtered at 5 Hz), ki 5, u_max 80 (the
# manual tuning against this sim's nominal dynamics, without the predictor).
control:
  xy:  {kp: 120, ki: 5, kd: 60, u_max: 80, nu: 0.7, e_max: 0.3, anti_windup: multi_type, d_cutoff_hz: 5}
  z:   {kp: 80, ki: 10, kd: 10, u_max: 60, nu: 0.7, e_max: 0.2, anti_windup: multi_type, d_cutoff_hz: 5}
  yaw: {kp: 80, ki: 5, kd: 0, u_max: 50, nu: 0.7, e_max: 0.3, anti_windup: multi_type}
  # The law. leader_feedforward: the slot's (or the trajectory's) velocity and acceleration through
  # each drone's inverse model, rc = (v + tau a)/k per axis; predictor: the feedback acts on the
  # state predicted one delay ahead (core/predictor.hpp). Both false: the paper's law as written.
  leader_feedforward: true
  predictor: true
  tuning: auto                # manual | auto
  auto_tuning: {closed_loop_s: 0.3, residual_delay_s: 0.02}
  # The nominal model (core/axis_model.hpp): per axis k (m/s per rc unit; rad/s for yaw), k_neg
  # (for negative sticks; 0 = k), tau_s, delay_s. A drone without a calibration flies on it.
  # These are this sim's nominal dynamics (sim.dynamics below: 1.5 m/s at full stick = 0.015).
  model:
    x: {k: 0.015, tau_s: 0.4, delay_s: 0.1}
    y: {k: 0.015, tau_s: 0.4, delay_s: 0.1}
    z: {k: 0.010, tau_s: 0.4, delay_s: 0.1}
    yaw: {k: 0.0155, tau_s: 0.15, delay_s: 0.1}
  # Per-drone models measured by `skeinctl identify` (it writes this file); a drone not in it,
  # or no file yet, flies the nominal model. Relative paths: to this file's folder.
  calibration: /tmp/skein-sim/calibration.yaml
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
  geofence_min: [-4.5, -4.5, 0.0]   # world box, m; min < max on each axis (the simulated room is
  geofence_max: [4.5, 4.5, 2.5]     # 9 x 9 m: the circle of 1 m plus a 1.8 m column fits inside)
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
# The tolerances against the sim's noise: 1 mm mocap noise gives the low-passed (0.3) velocity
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
  path: /tmp/skein-sim/skeind.sock
  group: ""

# Flight logs (CSV per flight).
flight_log:
  enabled: true
  directory: /tmp/skein-sim/flights
  # Each drone's ticks.csv row every N-th loop tick (1-1000; events and timing rows: every
  # tick). A row is ~100 B: at 50 Hz 1000 drones write ~4.9 MB/s at 1, ~1 MB/s at 5.
  tick_every: 1

# ROS 2-compatible DDS topics (Cyclone DDS; README "With ROS 2"): the simulated lab as ROS tools
# see it. A skeind built without Cyclone DDS refuses this section (remove it there).
dds:
  enabled: true
  namespace: /skein           # topics <ns>/<drone>/{pose,setpoint,battery}, <ns>/status, /tf
  domain: 0                   # the DDS domain id (ROS_DOMAIN_ID), 0..232
  interface: lo               # loopback only: the simulated lab never leaves this machine
  peers: [127.0.0.1]          # unicast discovery (multicast on loopback is unreliable)
  publish_divisor: 1          # publish every loop tick (30 Hz)
  reference_timeout_s: 0.5    # `trajectory external`: a reference older than this -> hold, land
  accept_commands: false      # operator commands over DDS: not implemented (no authentication)

# ---- skein-sim only (skeind ignores this section) --------------------------------------------
# Every key is optional; the value shown is the default. skein-sim validates it and reports
# file:line:col: sim.key: rule for every mistake.
sim:
  physics_hz: 200             # physics step rate, [10, 2000] Hz (absolute deadlines)
  state_hz: 10                # Tello state datagrams per second, (0, 100]
  auto_land_s: 15             # a drone lands after this long without a command (> 0)
  up_axis: z                  # z | y: the world convention the sim's mocap emits (default: mocap.up_axis)
  natnet_version: "3.0"       # 3.0 | 3.1 | 4.0 | 4.1: what the NatNet server announces and encodes
  # natnet: {ids: [11, 12, 13]}  # the simulated Motive's streaming ids per drone, or `shuffle`
                              # (no id at its list position); default: each body_id, else 1..N.
                              # Fault lines `natnet_rename <drone> <name>` / `natnet_ids <drone>
                              # <id>` change the definitions mid-session (models-changed bit).
  mocap_latency_s: 0.0        # poses are this old when sent, [0, 1]
  # Lab bring-up (README "Lab bring-up: serials, access-point mode, plain Tellos"). Every drone
  # answers `sn?` with its `serial` above, else 0TQZKSIM000001.. by position; the sim needs every
  # drone's `ip` (a serial-only drone belongs in the daemon's config).
  # access_point: {uav2: 127.0.0.60}  # these drones start on their own access point at that
                              # address (loopback 127.x, no drone's ip): silent at their ip until
                              # `ap <ssid> <password>` (-> "OK,drone will reboot in 3s") reboots
                              # them into station mode there
  # plain_tello: [uav3]       # plain Tellos (SDK 1.3): no sdk?/sn?/SDK 3.0 commands (unknown
                              # command), `ap` ignored, no mission-pad state fields
  vrpn:                       # the VRPN server (served on TCP and UDP mocap.vrpn_port)
    answer_pings: true        # pong each client ping, as VRPN servers do; false reproduces a server
                              # that does not (real clients warn "No response from server")
  noise:
    position_m: 0.001         # 1-sigma per axis, [0, 0.1]
    orientation_rad: 0.002    # 1-sigma small rotation per axis, [0, 0.2]
  battery:
    start_pct: 100            # [0, 100]
    drain_pct_per_s: 0.13     # while the motors run (about 12 min from full to the floor), >= 0
    floor_pct: 10             # at the floor the drone lands; takeoff/moves answer "error Motor stop"
  reboot_silent_s: 3.0        # how long `reboot <drone>` keeps a drone silent, >= 0
  start_spacing_m: 1.0        # drones start on the ground on a grid (rows of 10) this far apart
  seed: 1                     # noise and packet-loss random seed
  # The Tello firmware: realistic (as real Tello EDU firmware behaves: no reply to emergency,
  # reads with units, SDK 3.0 commands, slow takeoff, reply latency, dropped rapid commands,
  # dirty replies, noisy state) | ideal (clean and immediate; for tests that need it).
  firmware: realistic
  tello:                      # the realistic firmware's knobs (ideal ignores them)
    takeoff_min_s: 5.0        # takeoff replies ok this long after the command ...
    takeoff_max_s: 7.0        # ... up to this (seeded uniform), [0, 60]
    reply_latency_s: 0.045    # command -> reply delay (an EDU measured 43-51 ms), [0, 2]
    reply_jitter_s: 0.005     # ... +- this, uniform, [0, 1]
    rapid_window_s: 0.1       # a non-rc command this soon after the previous one ...
    rapid_drop_p: 0.5         # ... is dropped (no reply, not done) with this probability
    move_error_m: 0.03        # moves end up to this far off target per axis, [0, 0.5]
    faults:                   # probabilities in [0, 1]
      garbage: 0.01           # a reply replaced by one garbage byte (0xCC or 0xFF)
      error: 0.0              # a control/set command refused with `error`
      motor_stop: 0.0         # ... with `error Motor stop`
      not_joystick: 0.0       # ... with `error Not joystick`
      no_valid_imu: 0.0       # ... with `error No valid imu`
      auto_land: 0.0          # ... with `error Auto land`
  control: 127.0.0.1:9900     # fault endpoint (UDP, one line per datagram, answers ok / error ...)
  ground_truth: ""            # CSV of every physics step ("" = none; --ground-truth FILE)
  truth_file: ""              # JSON of every drone's true dynamics, written at start ("" = none;
                              # --truth FILE): {"spread", "seed", "drones": [{"name", "ip", "x":
                              # {"k", "tau_s", "delay_s"}, "y", "z", "yaw"}]} in core/axis_model.hpp's
                              # units (k per rc unit: m/s, rad/s for yaw; x = rc b, y = -rc a,
                              # z = rc c, yaw = -rc d)
  scenario: ""                # timed fault events, YAML ("" = none; --scenario FILE)
  # Body-frame rc -> first-order velocity response per axis: v' = (k rc/100 - v) / tau.
  # Defaults: a Tello in slow mode (tello_gazebo's 8 m/s full stick is fast mode).
  dynamics:
    full_stick_xy_mps: 1.5    # horizontal speed at |rc| = 100
    full_stick_z_mps: 1.0     # vertical speed at |rc| = 100
    full_stick_yaw_rps: 1.55  # yaw rate at |rc| = 100, rad/s (drone_arena's calibration)
    tau_xy_s: 0.4
    tau_z_s: 0.4
    tau_yaw_s: 0.15
    max_acc_xy: 2.5           # m/s^2
    max_acc_z: 2.0            # m/s^2
    delay_s: 0.1              # rc transport delay (Wi-Fi + onboard), [0, 2]
    takeoff_alt_m: 0.8        # takeoff climbs to this height, then replies ok
    takeoff_spinup_s: 1.0
    takeoff_climb_mps: 0.5
    land_mps: 0.5
    downwash_radius_m: 0.3    # a drone below another within this horizontal distance ...
    downwash_height_m: 1.0    # ... and this height difference ...
    downwash_acc: 1.5         # ... is pushed down by up to this much (m/s^2)
    # spread: per-drone true dynamics, drawn from (seed, drone index) (absent = off: every drone
    # flies exactly the values above). Every key is optional; shown are the defaults. Per drone:
    # each axis's gain (x forward, y lateral, z, yaw) = its full-stick value above x
    # U(1 - k_pct/100, 1 + k_pct/100); tau of x, y, z ~ U(tau_s), yaw's ~ U(tau_s) x
    # tau_yaw_s / tau_xy_s; one delay ~ U(delay_s) for all rc channels. Logged at start.
    # spread: {seed: 1, k_pct: 30, tau_s: [0.25, 0.6], delay_s: [0.06, 0.16]}
    #                         # seed: default sim.seed; k_pct in [0, 90]; tau_s: [min, max] > 0;
    #                         # delay_s: [min, max] in [0, 1]
