// Flight-log writer thread and CSV formatting (see flight_log.hpp).
#include "skein/daemon/flight_log.hpp"

#include <spdlog/spdlog.h>
#include <time.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "skein/rt/clock.hpp"
#include "skein/rt/realtime.hpp"

namespace skein::daemon {

namespace fs = std::filesystem;

namespace {

// A fixed char field as a string_view, bounded even without a NUL.
template <std::size_t N>
std::string_view field(const char (&a)[N]) noexcept {
  return std::string_view(a, ::strnlen(a, N));
}

// RFC 4180 quoting when the value needs it.
std::string csv(std::string_view s) {
  bool quote = false;
  for (char c : s)
    if (c == ',' || c == '"' || c == '\n' || c == '\r') quote = true;
  if (!quote) return std::string(s);
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string utc_stamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
  return buf;
}

std::string enum_name(const std::function<std::string(std::uint8_t)>& f, std::uint8_t v) {
  if (f) {
    std::string s = f(v);
    if (!s.empty()) return s;
  }
  return std::to_string(v);
}

}  // namespace

FlightLogger::FlightLogger(FlightLogOptions options, FlightLogNames names)
    : opt_(std::move(options)), names_(std::move(names)), ring_(opt_.capacity) {
  if (!opt_.open_file)
    opt_.open_file = [](const std::string& p) { return std::fopen(p.c_str(), "w"); };
  if (opt_.writer_thread) {
    writer_ = std::thread([this] { writer_main(); });
    rt::set_thread_name(writer_.native_handle(), "skein-log");
  }
}

FlightLogger::~FlightLogger() {
  {
    std::lock_guard lk(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (writer_.joinable()) writer_.join();
  std::lock_guard lk(mu_);
  drain_locked();
  close_locked();
}

bool FlightLogger::push(const LogRecord& r) noexcept {
  if (r.type == LogRecord::Type::tick && opt_.tick_every > 1 && r.tick % opt_.tick_every != 0) {
    decimated_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  if (ring_.push(r)) return true;
  dropped_full_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

void FlightLogger::writer_main() {
  std::unique_lock lk(mu_);
  while (!stop_) {
    cv_.wait_for(lk, std::chrono::milliseconds(50), [this] { return stop_; });
    drain_locked();
  }
}

std::optional<std::string> FlightLogger::begin_flight(std::optional<std::int64_t> t0_ns) {
  std::lock_guard lk(mu_);
  drain_locked();
  close_locked();
  if (!opt_.enabled) return std::nullopt;
  open_ = true;
  failed_ = false;
  t0_ns_ = t0_ns ? *t0_ns : rt::mono_ns();
  ++st_.flights;
  ++flight_no_;
  std::error_code ec;
  fs::create_directories(opt_.directory, ec);
  if (ec) {
    fail_locked("cannot create flight-log directory '" + opt_.directory + "': " + ec.message());
    return std::nullopt;
  }
  const std::string stamp = utc_stamp();
  fs::path dir;
  for (int attempt = 0;; ++attempt) {
    dir = fs::path(opt_.directory) / (stamp + "-" + std::to_string(flight_no_));
    if (fs::create_directory(dir, ec)) break;
    if (ec || attempt > 1000) {
      fail_locked("cannot create flight directory '" + dir.string() +
                  "': " + (ec ? ec.message() : std::string("name taken")));
      return std::nullopt;
    }
    ++flight_no_;  // exists already (e.g. an earlier run in the same second): next number
  }
  flight_dir_ = dir.string();
  struct Want {
    std::FILE** f;
    const char* name;
    const char* header;
  };
  const Want want[] = {
      {&files_.ticks, "ticks.csv",
       "time,tick,drone,fleet_state,drone_mode,mocap_valid,x,y,z,yaw,sp_x,sp_y,sp_z,sp_yaw,"
       "formation_error,rc_a,rc_b,rc_c,rc_d,sp_ahead_s\n"},
      {&files_.events, "events.csv", "time,drone,kind,text\n"},
      {&files_.timing, "timing.csv",
       "time,tick,lateness_us,compute_us,overrun,remote_capture_ns\n"},
  };
  for (const Want& w : want) {
    const std::string p = (dir / w.name).string();
    errno = 0;
    *w.f = opt_.open_file(p);
    if (*w.f == nullptr) {
      fail_locked("cannot open flight log '" + p + "': " + std::strerror(errno ? errno : EIO));
      return std::nullopt;
    }
    if (std::fputs(w.header, *w.f) < 0) {
      fail_locked("cannot write flight log '" + p + "': " + std::strerror(errno ? errno : EIO));
      return std::nullopt;
    }
  }
  write_meta_locked(dir / "flight.json");
  return flight_dir_;
}

// flight.json: the flight's clock anchor and names, so that tools/report can align the log with
// other clocks (the sim's ground truth) and knows the drones. A failure here is reported like
// any other flight-log failure but does not fail the flight's CSV files.
void FlightLogger::write_meta_locked(const fs::path& path) {
  std::FILE* f = opt_.open_file(path.string());
  if (f == nullptr) {
    fail_locked("cannot open flight log '" + path.string() +
                "': " + std::strerror(errno ? errno : EIO));
    return;
  }
  std::string drones;
  for (const auto& d : names_.drones) drones += (drones.empty() ? "\"" : ", \"") + d + "\"";
  std::fprintf(f, "{\"t0_monotonic_s\": %.9f, \"leader\": \"%s\", \"drones\": [%s]}\n",
               static_cast<double>(t0_ns_) * 1e-9, names_.leader.c_str(), drones.c_str());
  std::fclose(f);
}

void FlightLogger::end_flight() {
  std::lock_guard lk(mu_);
  drain_locked();
  close_locked();
}

void FlightLogger::flush() {
  std::lock_guard lk(mu_);
  drain_locked();
}

FlightLogStats FlightLogger::stats() const noexcept {
  FlightLogStats s;
  {
    std::lock_guard lk(mu_);
    s = st_;
  }
  s.dropped_full = dropped_full_.load(std::memory_order_relaxed);
  s.decimated = decimated_.load(std::memory_order_relaxed);
  return s;
}

std::string FlightLogger::current_flight() const {
  std::lock_guard lk(mu_);
  return open_ && !failed_ ? flight_dir_ : std::string();
}

void FlightLogger::fail_locked(const std::string& what) {
  ++st_.io_errors;
  if (!failed_) spdlog::error("flight log: {} (this flight's records are dropped)", what);
  failed_ = true;
}

void FlightLogger::drain_locked() {
  LogRecord r;
  bool any = false;
  while (ring_.pop(r)) {
    any = true;
    if (!open_) {
      ++st_.discarded_idle;
    } else if (failed_) {
      ++st_.dropped_io;
    } else {
      errno = 0;
      write_record_locked(r);
    }
  }
  if (any) flush_files_locked();
}

// Records count as written only once their batch reached the file system.
void FlightLogger::flush_files_locked() {
  if (open_ && !failed_) {
    for (std::FILE* f : {files_.ticks, files_.events, files_.timing}) {
      errno = 0;
      if (f != nullptr && (std::fflush(f) != 0 || std::ferror(f))) {
        fail_locked("write error in '" + flight_dir_ + "': " + std::strerror(errno ? errno : EIO));
        break;
      }
    }
  }
  if (failed_)
    st_.dropped_io += batch_;
  else
    st_.written += batch_;
  batch_ = 0;
}

std::string FlightLogger::drone_name(std::uint16_t i) const {
  if (i == kFleetEvent) return "-";
  if (i < names_.drones.size()) return names_.drones[i];
  return std::to_string(i);
}

void FlightLogger::write_record_locked(const LogRecord& r) {
  const double t = static_cast<double>(r.t_ns - t0_ns_) * 1e-9;
  int n = 0;
  switch (r.type) {
    case LogRecord::Type::tick: {
      const DroneRecord& d = r.record;
      n = std::fprintf(
          files_.ticks,
          "%.6f,%u,%s,%s,%s,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%d,%d,%.3f\n", t,
          r.tick, csv(drone_name(r.drone)).c_str(),
          csv(enum_name(names_.fleet_state, static_cast<std::uint8_t>(r.fleet_state))).c_str(),
          csv(enum_name(names_.drone_mode, static_cast<std::uint8_t>(d.mode))).c_str(),
          d.pose_ok ? 1 : 0, d.position[0], d.position[1], d.position[2], d.yaw, d.setpoint[0],
          d.setpoint[1], d.setpoint[2], d.setpoint_yaw, d.formation_error, d.rc[0], d.rc[1],
          d.rc[2], d.rc[3], d.setpoint_ahead_s);
      break;
    }
    case LogRecord::Type::event:
      n = std::fprintf(files_.events, "%.6f,%s,%s,%s\n", t, csv(drone_name(r.drone)).c_str(),
                       csv(field(r.event.kind)).c_str(), csv(field(r.event.text)).c_str());
      break;
    case LogRecord::Type::timing:
      n = std::fprintf(files_.timing, "%.6f,%u,%.3f,%.3f,%d,%lld\n", t, r.tick,
                       r.timing.lateness_ns * 1e-3, r.timing.compute_ns * 1e-3,
                       r.timing.overrun ? 1 : 0,
                       static_cast<long long>(r.timing.remote_capture_ns));
      break;
    default:
      ++st_.dropped_io;  // an unknown type: nothing to write
      return;
  }
  ++batch_;
  if (n < 0)
    fail_locked("write error in '" + flight_dir_ + "': " + std::strerror(errno ? errno : EIO));
}

void FlightLogger::close_locked() {
  flush_files_locked();
  for (std::FILE** f : {&files_.ticks, &files_.events, &files_.timing}) {
    if (*f != nullptr) std::fclose(*f);
    *f = nullptr;
  }
  open_ = false;
  failed_ = false;
  flight_dir_.clear();
}

}  // namespace skein::daemon
