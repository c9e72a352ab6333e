// Over 500 lines on purpose: the simulated lab's one asio loop (drones' sockets, mocap servers,
// physics and mocap timers, fault script); each piece is a short handler over the same state.
#include "skein/sim/lab.hpp"

#include <sys/resource.h>

#include <boost/asio.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <utility>

#include "skein/sim/ground_truth.hpp"
#include "skein/sim/natnet_server.hpp"
#include "skein/sim/spread.hpp"
#include "skein/sim/tello_drone.hpp"
#include "skein/sim/vrpn_server.hpp"
#include "skein/sim/world.hpp"

namespace skein::sim {

namespace asio = boost::asio;
using udp = asio::ip::udp;
using Clock = std::chrono::steady_clock;

namespace {

std::vector<core::Vec3> start_grid(std::size_t n, double spacing) {
  std::vector<core::Vec3> out;
  const std::size_t row = 10, cols = std::min(n, row);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = -static_cast<double>(i / row) * spacing;
    const double y = (static_cast<double>(cols - 1) / 2.0 - static_cast<double>(i % row)) * spacing;
    out.emplace_back(x, y, 0.0);
  }
  return out;
}

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec +
         1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

}  // namespace

struct DroneLink {
  explicit DroneLink(asio::io_context& io) : socket(io) {}
  udp::socket socket;
  std::array<char, 2048> buf{};
  udp::endpoint from;
  udp::endpoint last_sender;  // where deferred replies go
  bool has_sender = false;
  udp::endpoint state_to;
  bool has_state_to = false;
  double loss[3] = {0, 0, 0};  // commands, replies, state
  double occluded_until = -1.0;
  bool hidden = false;      // `hide`: missing from the mocap stream
  unsigned generation = 0;  // bumped at each rebind: a stale receive handler stops
  std::string bound_ip;     // where the socket listens now ("" before bind_all)
  std::string station_ip;   // the station-mode address (the config's ip; `dhcp` moves it)
  std::string ap_ip;        // the access-point address ("" = starts in station mode)
  std::string dhcp_ip;      // `dhcp`: the station address from the next reboot on ("" = none)
  int seen_reboots = 0;     // TelloDrone::reboots() when last looked at
};

struct Lab::Impl {
  explicit Impl(LabOptions o)
      : opt(std::move(o)),
        cfg(opt.config),
        world(cfg.lab.drones.size(), cfg.sim.dynamics,
              start_grid(cfg.lab.drones.size(), cfg.sim.start_spacing_m),
              fleet_dynamics(cfg.sim.dynamics, cfg.sim.spread, cfg.lab.drones.size())),
        physics_timer(io),
        mocap_timer(io),
        signals(io, SIGINT, SIGTERM),
        control(io),
        rng(cfg.sim.seed) {
    for (std::size_t i = 0; i < cfg.lab.drones.size(); ++i) {
      const auto& dc = cfg.lab.drones[i];
      if (dc.ip.empty())
        throw std::runtime_error("drone " + dc.name + " has no ip (skein-sim binds every drone)");
      TelloParams p = cfg.sim.tello;
      char sn[32];
      std::snprintf(sn, sizeof sn, "0TQZKSIM%06zu", i + 1);
      p.serial = dc.serial.empty() ? std::string(sn) : dc.serial;
      auto link = std::make_unique<DroneLink>(io);
      link->station_ip = dc.ip;
      for (const auto& a : cfg.sim.access_point)
        if (a.drone == dc.name) link->ap_ip = a.ip;
      p.access_point = !link->ap_ip.empty();
      for (const auto& pl : cfg.sim.plain_tello)
        if (pl.drone == dc.name) p.model = TelloModel::plain;
      drones.emplace_back(world, i, p);
      links.push_back(std::move(link));
      pose_of.push_back(i);
    }
    // --drones N replaces the configured drones: a name in the sim section may be gone.
    for (const auto* list : {&cfg.sim.access_point, &cfg.sim.plain_tello})
      for (const auto& n : *list)
        if (drone_of(n.drone) < 0)
          throw std::runtime_error("the sim section names drone '" + n.drone +
                                   "', which is not in the lab");
    if (!cfg.sim.scenario.empty()) scenario = load_scenario(cfg.sim.scenario);
    if (!cfg.sim.ground_truth.empty())
      ground_truth = std::make_unique<GroundTruthWriter>(cfg.sim.ground_truth);
  }

  LabOptions opt;
  SimConfig& cfg;
  asio::io_context io;
  World world;
  std::deque<TelloDrone> drones;  // stable addresses (they hold a World&)
  std::vector<std::unique_ptr<DroneLink>> links;
  std::vector<std::size_t> pose_of;  // body i's mocap pose is world body pose_of[i] (`swap`)
  asio::steady_timer physics_timer, mocap_timer;
  asio::signal_set signals;
  udp::socket control;
  std::array<char, 1024> control_buf{};
  udp::endpoint control_from;
  std::mt19937 rng;
  std::uniform_real_distribution<double> uni{0.0, 1.0};
  std::normal_distribution<double> gauss{0.0, 1.0};
  std::vector<FaultEvent> scenario;
  std::size_t scenario_next = 0;
  std::unique_ptr<GroundTruthWriter> ground_truth;
  Clock::time_point t0, physics_deadline, mocap_deadline;
  std::uint64_t physics_ticks = 0, mocap_frames = 0;
  // On time: a tick that starts before the next one is due (its timer keeps absolute deadlines,
  // so a late one is followed by back-to-back catch-up ticks that count late too).
  struct OnTime {
    std::uint64_t late = 0;
    double max_late_s = 0;
    void add(double late_s, double period_s) {
      if (late_s > period_s) ++late;
      max_late_s = std::max(max_late_s, late_s);
    }
  } physics_on_time, mocap_on_time;
  double now = 0.0;  // sim time (s)
  double stall_until = -1.0;
  std::deque<std::vector<MocapBody>> mocap_history;  // for sim.mocap_latency_s
  std::unique_ptr<NatNetServer> natnet;
  FrameIn frame_in;  // publish()'s frame, its storage kept from frame to frame
  std::vector<NatNetModel> natnet_models;  // per drone: the body's name and streaming id
  std::unique_ptr<VrpnServer> vrpn;
  // Replies waiting out the firmware's reply latency (TelloDrone::reply_delay_s), sent by the
  // physics tick once due (sim time).
  struct Outgoing {
    double due;
    std::size_t drone;
    std::string text;
    udp::endpoint to;
  };
  std::deque<Outgoing> outbox;

  void reply(std::size_t i, std::string text, const udp::endpoint& to) {
    const double delay = drones[i].reply_delay_s();
    if (delay <= 0.0)
      send(i, text, to);
    else
      outbox.push_back({now + delay, i, std::move(text), to});
  }
  void flush_outbox() {  // one pass (1000 drones' replies wait here at a start)
    std::erase_if(outbox, [&](const Outgoing& o) {
      if (drones[o.drone].silent(now)) return true;  // rebooted before the reply left
      if (o.due > now) return false;
      send(o.drone, o.text, o.to);
      return true;
    });
  }

  void start_mocap() {
    const auto& m = cfg.lab.mocap;
    if (m.protocol == config::MocapProtocol::vrpn) {
      std::vector<std::string> trackers;
      for (const auto& d : cfg.lab.drones)
        trackers.push_back(d.body_name.empty() ? d.name : d.body_name);
      vrpn = std::make_unique<VrpnServer>(m.server_ip, m.vrpn_port, std::move(trackers),
                                          VrpnServerOptions{cfg.sim.vrpn_answer_pings});
      return;
    }
    const auto& v = cfg.sim.natnet_version;  // validated: "3.0" .. "4.1"
    mocap::natnet::Version ver{v[0] - '0', v[2] - '0'};
    // Motive's streaming ids are its own (sim.natnet.ids), not the drones' list positions.
    // streaming_ids throws std::invalid_argument naming a bad sim.natnet.ids.
    const std::vector<int> ids =
        streaming_ids(cfg.lab.drones, cfg.sim.natnet_ids, cfg.sim.natnet_shuffle, cfg.sim.seed);
    natnet_models.clear();
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const auto& d = cfg.lab.drones[i];
      natnet_models.push_back({d.body_name.empty() ? d.name : d.body_name, ids[i]});
    }
    natnet = std::make_unique<NatNetServer>(m, ver, natnet_models);
    // The largest frame and definitions this lab sends (every body present) must each fit one
    // datagram, as Motive's do: say so now, naming the sizes, rather than mid-run.
    // (1024 bodies make 38.9 kB frames in 3.x/4.0, 39.0 kB in 4.1: README "NatNet at 1000".)
    FrameIn all;
    all.bodies.resize(natnet_models.size());
    (void)encode_frame(ver, all);
    (void)encode_model_def(ver, natnet_models);
  }
  void poll_mocap() {
    if (natnet) natnet->poll();
    if (vrpn) vrpn->poll();
  }

  // Sim time is the physics clock: every event is stamped with the last stepped time.
  double sim_now() const { return static_cast<double>(physics_ticks) / cfg.sim.physics_hz; }
  bool lose(double p) { return p > 0.0 && uni(rng) < p; }
  int drone_of(const std::string& name) const { return cfg.lab.drone_index(name); }

  // Where drone i listens: its access point while it is in access-point mode, else its station
  // address.
  const std::string& address_of(std::size_t i) const {
    return drones[i].access_point() && !links[i]->ap_ip.empty() ? links[i]->ap_ip
                                                                : links[i]->station_ip;
  }

  // (Re)binds drone i's socket at address_of(i). Returns "" or the reason it failed.
  std::string bind_drone(std::size_t i) {
    DroneLink& l = *links[i];
    const std::string& ip = address_of(i);
    boost::system::error_code ec;
    if (l.socket.is_open()) l.socket.close(ec);
    ++l.generation;
    l.has_sender = l.has_state_to = false;
    l.bound_ip = ip;
    udp::endpoint ep(asio::ip::make_address_v4(ip),
                     static_cast<unsigned short>(cfg.lab.tello.drone_port));
    l.socket.open(udp::v4(), ec);
    if (!ec) l.socket.bind(ep, ec);
    if (ec)
      return "cannot bind drone " + cfg.lab.drones[i].name + " to " + ip + ":" +
             std::to_string(cfg.lab.tello.drone_port) + ": " + ec.message();
    receive(i);
    return "";
  }

  // After a reboot (the `reboot` fault or command, `ap`): a pending `dhcp` address takes effect
  // and the socket moves if the drone's address changed.
  void after_reboot(std::size_t i) {
    DroneLink& l = *links[i];
    l.seen_reboots = drones[i].reboots();
    if (!l.dhcp_ip.empty()) l.station_ip = std::exchange(l.dhcp_ip, std::string());
    if (address_of(i) == l.bound_ip) return;
    const std::string err = bind_drone(i);
    if (!err.empty()) std::fprintf(stderr, "skein-sim: %s\n", err.c_str());
  }

  // The drone that listens at `ip` now or will after its next reboot, other than `self`, or -1.
  int drone_at(const std::string& ip, std::size_t self) const {
    for (std::size_t j = 0; j < links.size(); ++j)
      if (j != self && (links[j]->bound_ip == ip || links[j]->station_ip == ip ||
                        links[j]->dhcp_ip == ip || links[j]->ap_ip == ip))
        return static_cast<int>(j);
    return -1;
  }

  void bind_all() {
    for (std::size_t i = 0; i < links.size(); ++i) {
      const std::string err = bind_drone(i);
      if (!err.empty()) throw std::runtime_error(err);
      links[i]->seen_reboots = drones[i].reboots();
    }
    udp::endpoint cep(asio::ip::make_address_v4(cfg.sim.control_ip),
                      static_cast<unsigned short>(cfg.sim.control_port));
    boost::system::error_code ec;
    control.open(udp::v4(), ec);
    if (!ec) control.bind(cep, ec);
    if (ec)
      throw std::runtime_error("cannot bind the fault endpoint " + cfg.sim.control_ip + ":" +
                               std::to_string(cfg.sim.control_port) + ": " + ec.message());
    receive_control();
    start_mocap();
  }

  void send(std::size_t i, const std::string& text, const udp::endpoint& to) {
    boost::system::error_code ec;
    links[i]->socket.send_to(asio::buffer(text), to, 0, ec);  // loss of a datagram is UDP's way
  }

  void receive(std::size_t i) {
    DroneLink& l = *links[i];
    const unsigned gen = l.generation;
    l.socket.async_receive_from(asio::buffer(l.buf), l.from,
                                [this, i, gen](const boost::system::error_code& ec, std::size_t n) {
                                  if (ec == asio::error::operation_aborted) return;
                                  if (gen != links[i]->generation) return;  // socket rebound
                                  if (!ec) on_datagram(i, n);
                                  receive(i);
                                });
  }

  void on_datagram(std::size_t i, std::size_t n) {
    DroneLink& l = *links[i];
    TelloDrone& d = drones[i];
    now = sim_now();
    if (lose(l.loss[0]) || d.silent(now)) return;
    const std::string_view text(l.buf.data(), n);
    const bool was_sdk = d.sdk_mode();
    auto reply = d.handle(text, now);
    if (d.sdk_mode()) {
      l.last_sender = l.from;
      l.has_sender = true;
    }
    const int state_port = d.state_port() > 0 ? d.state_port() : cfg.lab.tello.state_port;
    if (d.sdk_mode() && (!was_sdk || text.substr(0, 7) == "command")) {
      l.state_to = udp::endpoint(l.from.address(), static_cast<unsigned short>(state_port));
      l.has_state_to = true;
    }
    // SDK 3.0 `port <state> <video>`: the state stream moves to that port (tello-sdk.md).
    if (l.has_state_to && l.state_to.port() != state_port)
      l.state_to.port(static_cast<unsigned short>(state_port));
    if (!d.sdk_mode()) l.has_state_to = false;  // the `reboot` command: no state until `command`
    if (reply && !lose(l.loss[1])) this->reply(i, *reply, l.from);
  }

  void receive_control() {
    control.async_receive_from(asio::buffer(control_buf), control_from,
                               [this](const boost::system::error_code& ec, std::size_t n) {
                                 if (ec == asio::error::operation_aborted) return;
                                 if (!ec) {
                                   now = sim_now();
                                   const std::string reply =
                                       line(std::string(control_buf.data(), n));
                                   boost::system::error_code e2;
                                   control.send_to(asio::buffer(reply), control_from, 0, e2);
                                 }
                                 receive_control();
                               });
  }

  std::string line(std::string text) {
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' '))
      text.pop_back();
    if (text == "stats") return "ok " + stats_line();
    if (text.rfind("pose ", 0) == 0) {
      const int k = drone_of(text.substr(5));
      if (k < 0) return "error unknown drone '" + text.substr(5) + "'";
      const Body& b = world.body(static_cast<std::size_t>(k));
      char buf[160];
      std::snprintf(buf, sizeof buf, "ok %.4f %.4f %.4f %.4f %s", b.pos.x(), b.pos.y(), b.pos.z(),
                    b.yaw, motor_name(b.motor));
      return buf;
    }
    std::string err;
    auto e = parse_fault(text, err);
    if (!e) return "error " + err;
    return apply(*e);
  }

  std::string apply(const FaultEvent& e) {
    if (e.kind == FaultKind::stall) {
      stall_until = now + e.duration_s;
      return "ok";
    }
    if (e.kind == FaultKind::up_axis) {
      cfg.sim.up_axis = e.up_axis;  // what sim.up_axis sets at start (mocap_snapshot reads it)
      return "ok";
    }
    const int k = drone_of(e.drone);
    if (k < 0) return "error unknown drone '" + e.drone + "'";
    const auto i = static_cast<std::size_t>(k);
    switch (e.kind) {
      case FaultKind::gust:
        world.gust(i, e.accel, e.duration_s, now);
        break;
      case FaultKind::loss:
        links[i]->loss[static_cast<int>(e.direction)] = e.value;
        break;
      case FaultKind::reboot:
        drones[i].reboot(now, e.duration_s);
        links[i]->has_state_to = false;
        break;
      case FaultKind::occlude:
        links[i]->occluded_until = now + e.duration_s;
        break;
      case FaultKind::battery:
        drones[i].set_battery(e.value);
        break;
      case FaultKind::reply:
        drones[i].script_reply(e.text, e.count);
        break;
      case FaultKind::natnet_rename:
      case FaultKind::natnet_id:
        if (!natnet) return "error natnet faults need mocap.protocol natnet";
        if (e.kind == FaultKind::natnet_rename)
          natnet_models[i].name = e.text;
        else
          natnet_models[i].id = static_cast<int>(e.value);
        natnet->set_models(natnet_models);
        break;
      case FaultKind::dhcp: {
        const int j = drone_at(e.text, i);
        if (j >= 0)
          return "error " + e.text + " is drone " +
                 cfg.lab.drones[static_cast<std::size_t>(j)].name + "'s address";
        if (e.text == cfg.lab.mocap.server_ip || e.text == cfg.sim.control_ip)
          return "error " + e.text + " is the sim's mocap or fault-endpoint address";
        links[i]->dhcp_ip = e.text;
        break;
      }
      case FaultKind::swap: {
        const int j = drone_of(e.other);
        if (j < 0) return "error unknown drone '" + e.other + "'";
        std::swap(pose_of[i], pose_of[static_cast<std::size_t>(j)]);
        break;
      }
      case FaultKind::hide:
      case FaultKind::show:
        links[i]->hidden = e.kind == FaultKind::hide;
        break;
      case FaultKind::place: {
        const Body& b = world.body(i);
        const double yaw = e.yaw_deg ? *e.yaw_deg * std::numbers::pi / 180.0 : b.yaw;
        if (!world.place(i, e.position, yaw))
          return std::string("error place: ") + cfg.lab.drones[i].name + " is " +
                 motor_name(b.motor) + ", not landed";
        break;
      }
      case FaultKind::stall:
      case FaultKind::up_axis:
        break;
    }
    return "ok";
  }

  void physics_tick() {
    const double dt = 1.0 / cfg.sim.physics_hz;
    now = static_cast<double>(physics_ticks + 1) * dt;
    ++physics_ticks;
    while (scenario_next < scenario.size() && scenario[scenario_next].at_s <= now) {
      const std::string r = apply(scenario[scenario_next]);
      if (r != "ok")
        std::fprintf(stderr, "skein-sim: scenario event %zu: %s\n", scenario_next, r.c_str());
      ++scenario_next;
    }
    poll_mocap();
    world.step(dt, now);
    const auto state_every = static_cast<std::uint64_t>(
        std::max(1.0, std::round(cfg.sim.physics_hz / cfg.sim.state_hz)));
    const bool state_now = physics_ticks % state_every == 0;
    for (std::size_t i = 0; i < drones.size(); ++i) {
      TelloDrone& d = drones[i];
      DroneLink& l = *links[i];
      auto done = d.update(now, dt);
      if (d.reboots() != l.seen_reboots) after_reboot(i);
      if (done && l.has_sender && !d.silent(now) && !lose(l.loss[1]))
        reply(i, *done, l.last_sender);
      if (state_now && d.sdk_mode() && l.has_state_to && !d.silent(now) && !lose(l.loss[2]))
        send(i, d.state_string(now), l.state_to);
      if (ground_truth) ground_truth->write(now, cfg.lab.drones[i].name, world.body(i));
    }
    if (!outbox.empty()) flush_outbox();
    if (ground_truth && physics_ticks % 50 == 0) ground_truth->flush();
  }

  void mocap_snapshot(std::vector<MocapBody>& out) {
    out.resize(drones.size());
    const double pn = cfg.sim.noise_position_m, rn = cfg.sim.noise_orientation_rad;
    for (std::size_t i = 0; i < drones.size(); ++i) {
      const std::size_t src = pose_of[i];  // `swap`: another body's pose under this one's name
      const Body& b = world.body(src);
      core::Pose pose;
      pose.position = b.pos + core::Vec3(gauss(rng), gauss(rng), gauss(rng)) * pn;
      const core::Quat noise(1.0, 0.5 * rn * gauss(rng), 0.5 * rn * gauss(rng),
                             0.5 * rn * gauss(rng));
      pose.orientation = (world.orientation(src) * noise.normalized()).normalized();
      MocapBody& m = out[i];
      if (i < natnet_models.size()) {
        m.id = natnet_models[i].id;
        m.name = natnet_models[i].name;
      } else {
        m.id = cfg.lab.drones[i].body_id;
        m.name = cfg.lab.drones[i].body_name.empty() ? cfg.lab.drones[i].name
                                                     : cfg.lab.drones[i].body_name;
      }
      core::pose_to_mocap(pose, cfg.sim.up_axis, m.position, m.orientation);
      m.valid = now >= links[i]->occluded_until;
      m.present = !links[i]->hidden;
    }
  }

  void mocap_tick() {
    now = static_cast<double>(physics_ticks) / cfg.sim.physics_hz;
    ++mocap_frames;
    // The frames in flight (sim.mocap_latency_s), their storage recycled: at 1000 drones a
    // snapshot per frame allocated and freed 100 kB 120 times a second (heap trims and page
    // faults were the sim's largest cost).
    const auto lag =
        static_cast<std::size_t>(std::lround(cfg.sim.mocap_latency_s * cfg.lab.mocap.rate_hz));
    std::vector<MocapBody> next;
    if (mocap_history.size() > lag) {
      next = std::move(mocap_history.front());
      mocap_history.pop_front();
    }
    mocap_snapshot(next);
    mocap_history.push_back(std::move(next));
    while (mocap_history.size() > lag + 1) mocap_history.pop_front();
    if (now < stall_until) return;
    publish(mocap_history.front());
  }

  void publish(const std::vector<MocapBody>& bodies) {
    // A frame's exposure is at its scheduled time (the mocap deadline), however late this
    // thread gets to send it: a late wake-up shows as latency, as on a real system, and frames
    // sent back to back after a stall keep their true spacing.
    const double late_s =
        std::max(0.0, std::chrono::duration<double>(Clock::now() - mocap_deadline).count());
    const double lag_s = cfg.sim.mocap_latency_s + late_s;
    if (natnet) {
      FrameIn& f = frame_in;  // reused: no per-frame allocation of 1000 bodies
      f.bodies.clear();
      f.frame = static_cast<std::int32_t>(mocap_frames);
      f.timestamp = now - lag_s;
      for (const auto& b : bodies) {
        if (!b.present) continue;  // `hide`: not in the frame at all
        NatNetFrameBody nb;
        nb.id = b.id;
        nb.position = b.position;
        nb.orientation = b.orientation;
        nb.mean_error = static_cast<float>(cfg.sim.noise_position_m);
        nb.valid = b.valid;
        f.bodies.push_back(nb);
      }
      const std::uint64_t ticks = natnet->ticks();
      const auto lag_ticks =
          static_cast<std::uint64_t>(lag_s * static_cast<double>(natnet->clock_hz()));
      f.mid_exposure = ticks > lag_ticks ? ticks - lag_ticks : 0;
      f.data_received = ticks;
      natnet->send_frame(f);
    }
    if (vrpn) {
      std::vector<VrpnServer::Body> vb;
      vb.reserve(bodies.size());
      for (std::size_t i = 0; i < bodies.size(); ++i)
        if (bodies[i].valid && bodies[i].present)
          vb.push_back({i, bodies[i].position, bodies[i].orientation});
      const auto wall = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count();
      vrpn->send_frame(vb, wall - static_cast<std::int64_t>(lag_s * 1e9));
    }
  }

  std::string stats_line() const {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "physics %llu late %llu max_late_ms %.1f mocap %llu late %llu max_late_ms %.1f",
                  static_cast<unsigned long long>(physics_ticks),
                  static_cast<unsigned long long>(physics_on_time.late),
                  physics_on_time.max_late_s * 1e3, static_cast<unsigned long long>(mocap_frames),
                  static_cast<unsigned long long>(mocap_on_time.late),
                  mocap_on_time.max_late_s * 1e3);
    return buf;
  }

  static double seconds_past(Clock::time_point deadline) {
    return std::chrono::duration<double>(Clock::now() - deadline).count();
  }

  void arm_physics() {
    const double period = 1.0 / (cfg.sim.physics_hz * opt.realtime_factor);
    physics_deadline +=
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
    physics_timer.expires_at(physics_deadline);
    physics_timer.async_wait([this, period](const boost::system::error_code& ec) {
      if (ec) return;
      physics_on_time.add(seconds_past(physics_deadline), period);
      physics_tick();
      arm_physics();
    });
  }

  void arm_mocap() {
    const double period = 1.0 / (cfg.lab.mocap.rate_hz * opt.realtime_factor);
    mocap_deadline +=
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
    mocap_timer.expires_at(mocap_deadline);
    mocap_timer.async_wait([this, period](const boost::system::error_code& ec) {
      if (ec) return;
      mocap_on_time.add(seconds_past(mocap_deadline), period);
      mocap_tick();
      arm_mocap();
    });
  }
};

Lab::Lab(LabOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  if (impl_->cfg.lab.drones.empty()) throw std::runtime_error("the lab has no drones");
  if (!(impl_->opt.realtime_factor > 0.0) || impl_->opt.realtime_factor > 100.0)
    throw std::runtime_error("--realtime-factor must be in (0, 100]");
}

Lab::~Lab() = default;

void Lab::run() {
  Impl& m = *impl_;
  m.bind_all();
  m.signals.async_wait([&m](const boost::system::error_code& ec, int) {
    if (!ec) m.io.stop();
  });
  m.t0 = Clock::now();
  m.physics_deadline = m.mocap_deadline = m.t0;
  // Ground-truth `time` counts from t0; record t0 on CLOCK_MONOTONIC (steady_clock on Linux) so
  // that tools/report can put the truth and skeind's flight log on one time axis.
  if (!m.cfg.sim.ground_truth.empty()) {
    if (std::FILE* f = std::fopen((m.cfg.sim.ground_truth + ".json").c_str(), "w")) {
      std::fprintf(f, "{\"t0_monotonic_s\": %.9f, \"physics_hz\": %.3f}\n",
                   std::chrono::duration<double>(m.t0.time_since_epoch()).count(),
                   m.cfg.sim.physics_hz);
      std::fclose(f);
    }
  }
  // The drones' true dynamics: written (and, with a spread, logged) before the ready line, so a
  // tool that waits for it finds the file complete.
  if (!m.cfg.sim.truth_file.empty())
    write_truth_file(m.cfg.sim.truth_file, m.cfg.lab.drones, m.world, m.cfg.sim.spread);
  if (m.cfg.sim.spread.enabled)
    for (std::size_t i = 0; i < m.drones.size(); ++i)
      std::printf("skein-sim: %s\n",
                  truth_line(m.cfg.lab.drones[i].name, axis_truth(m.world.dynamics(i))).c_str());
  m.arm_physics();
  m.arm_mocap();
  const char* proto = m.cfg.lab.mocap.protocol == config::MocapProtocol::vrpn ? "vrpn" : "natnet";
  std::printf("skein-sim ready: %zu drones, %s %s on %s\n", m.drones.size(), proto,
              m.cfg.lab.mocap.protocol == config::MocapProtocol::vrpn
                  ? "07.35"
                  : m.cfg.sim.natnet_version.c_str(),
              m.cfg.lab.mocap.server_ip.c_str());
  std::fflush(stdout);
  asio::steady_timer bench(m.io), stats(m.io);
  const double cpu0 = cpu_seconds();
  std::function<void()> arm_stats = [&] {
    stats.expires_after(
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(m.opt.stats_s)));
    stats.async_wait([&](const boost::system::error_code& ec) {
      if (ec) return;
      std::printf("skein-sim stats: %s\n", m.stats_line().c_str());
      std::fflush(stdout);
      arm_stats();
    });
  };
  if (m.opt.stats_s > 0) arm_stats();
  if (m.opt.bench_s > 0) {
    bench.expires_after(
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(m.opt.bench_s)));
    bench.async_wait([&m](const boost::system::error_code& ec) {
      if (!ec) m.io.stop();
    });
  }
  m.io.run();
  if (m.ground_truth) m.ground_truth->flush();
  if (m.opt.bench_s > 0) {
    const double wall = std::chrono::duration<double>(Clock::now() - m.t0).count();
    const double cpu = cpu_seconds() - cpu0;
    const double expect_ticks = wall * m.cfg.sim.physics_hz * m.opt.realtime_factor;
    std::printf(
        "skein-sim bench: %zu drones, wall %.2f s, cpu %.2f s (%.1f %% of one core), physics "
        "ticks %llu of %.0f due (%.0f Hz), mocap frames %llu (%.1f Hz)\n",
        m.drones.size(), wall, cpu, 100.0 * cpu / wall,
        static_cast<unsigned long long>(m.physics_ticks), expect_ticks, m.cfg.sim.physics_hz,
        static_cast<unsigned long long>(m.mocap_frames), m.mocap_frames / wall);
    std::printf("skein-sim stats: %s\n", m.stats_line().c_str());
    std::fflush(stdout);
  }
}

void Lab::stop() {
  asio::post(impl_->io, [this] { impl_->io.stop(); });
}

std::string Lab::apply(const FaultEvent& e) {
  return impl_->apply(e);
}
std::string Lab::control_line(const std::string& line) {
  return impl_->line(line);
}
std::string Lab::stats_line() const {
  return impl_->stats_line();
}

}  // namespace skein::sim
