// The flight-log writer: the control loop pushes plain LogRecords into an SPSC ring (never
// blocks: a full ring counts a drop); a writer thread drains the ring into CSV files of the
// current flight directory.
//
// Flights are driven explicitly by the daemon (outside the loop): begin_flight() opens
// `<directory>/<YYYYmmdd-HHMMSS>-<n>/` (UTC time of the call, n = 1, 2, ... the flight number
// in this process, bumped further if that directory already exists) with
//   ticks.csv   time,tick,drone,fleet_state,drone_mode,mocap_valid,x,y,z,yaw,
//               sp_x,sp_y,sp_z,sp_yaw,formation_error,rc_a,rc_b,rc_c,rc_d
//   events.csv  time,drone,kind,text
//   timing.csv  time,tick,lateness_us,compute_us,overrun,remote_capture_ns
//   flight.json {"t0_monotonic_s": the CLOCK_MONOTONIC time `time` counts from, "leader", "drones"}
// and end_flight() closes it. `time` is seconds since begin_flight (CLOCK_MONOTONIC, from
// LogRecord::t_ns). Records that arrive while no flight is open are discarded (counted).
// A directory that cannot be created, a file that cannot be opened or a write error (full disk)
// is logged once per flight with spdlog::error and counted; that flight's records are then
// dropped and counted. Nothing of this ever blocks or stops the loop.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "skein/daemon/protocol.hpp"
#include "skein/rt/spsc_ring.hpp"

namespace skein::daemon {

/// LogRecord::drone value for an event that concerns the whole fleet ("-" in events.csv).
inline constexpr std::uint16_t kFleetEvent = 0xffff;

/// How enum values and drone indices become names in the CSV files (given by the daemon).
/// A missing callback, or an index past `drones`, writes the number.
struct FlightLogNames {
  std::vector<std::string> drones;                       // LogRecord::drone -> name
  std::string leader;                                    // written to flight.json
  std::function<std::string(std::uint8_t)> fleet_state;  // LogRecord::fleet_state -> name
  std::function<std::string(std::uint8_t)> drone_mode;   // LogRecord::drone_mode -> name
};

struct FlightLogOptions {
  std::string directory = "/var/lib/skein/flights";
  std::size_t capacity = 8192;  // ring slots (rounded up to a power of two)
  // Per-drone tick rows kept: those of every tick_every-th tick (LogRecord::tick % N == 0);
  // the others are left out in push() (counted), so they cost neither ring slots nor writer
  // time. Events and timing rows are always kept. 1: every row.
  std::uint32_t tick_every = 1;
  bool enabled = true;  // false: records are drained and discarded, no files
  // false: no writer thread; records are written only by flush()/begin_flight()/end_flight()
  // (tests use this to make the ring's fill level deterministic).
  bool writer_thread = true;
  // Test seam: opens a file for writing (default std::fopen(path, "w")).
  std::function<std::FILE*(const std::string& path)> open_file;
};

struct FlightLogStats {
  std::uint64_t written = 0;         // records written to a CSV file
  std::uint64_t dropped_full = 0;    // push() found the ring full
  std::uint64_t dropped_io = 0;      // the flight's files failed (unwritable dir, write error)
  std::uint64_t discarded_idle = 0;  // arrived while no flight was open (or logging disabled)
  std::uint64_t io_errors = 0;       // failures (directory, open, write), each counted once
  std::uint64_t flights = 0;         // flights begun
  std::uint64_t decimated = 0;       // tick rows left out by tick_every
};

class FlightLogger {
 public:
  /// Allocates the ring and starts the writer thread. Never call from the loop.
  FlightLogger(FlightLogOptions options, FlightLogNames names);
  /// Stops the writer, drains what is left into the open flight and closes it.
  ~FlightLogger();
  FlightLogger(const FlightLogger&) = delete;
  FlightLogger& operator=(const FlightLogger&) = delete;

  /// Control-loop safe: wait-free, no allocation. False (and counted) when the ring is full.
  /// A tick row that tick_every leaves out is counted and true. Only one thread (the loop) may
  /// push.
  bool push(const LogRecord& r) noexcept;

  /// Ends the open flight (if any) and opens a new flight directory; `t0_ns` is the
  /// CLOCK_MONOTONIC time that `time` columns count from (default: now). Returns the directory,
  /// or nullopt when it could not be created/opened (reported; the flight's records are dropped).
  /// Never call from the loop (file I/O, mutex).
  std::optional<std::string> begin_flight(std::optional<std::int64_t> t0_ns = std::nullopt);

  /// Drains the ring into the open flight and closes its files. Never call from the loop.
  void end_flight();

  /// Writes everything pushed so far and flushes the files (the writer does this by itself
  /// every ~50 ms). Never call from the loop.
  void flush();

  FlightLogStats stats() const noexcept;
  /// The open flight's directory, or "" when none is open.
  std::string current_flight() const;

 private:
  struct Files {
    std::FILE* ticks = nullptr;
    std::FILE* events = nullptr;
    std::FILE* timing = nullptr;
  };
  void writer_main();
  void drain_locked();
  void write_record_locked(const LogRecord& r);
  void close_locked();
  void flush_files_locked();
  void fail_locked(const std::string& what);
  void write_meta_locked(const std::filesystem::path& path);
  std::string drone_name(std::uint16_t i) const;

  FlightLogOptions opt_;
  FlightLogNames names_;
  rt::SpscRing<LogRecord> ring_;
  std::atomic<std::uint64_t> dropped_full_{0};  // the loop's only writes besides the ring
  std::atomic<std::uint64_t> decimated_{0};

  mutable std::mutex mu_;  // the writer thread and the daemon's calls; never the loop
  std::condition_variable cv_;
  bool stop_ = false;
  bool open_ = false;    // a flight is open (maybe failed)
  bool failed_ = false;  // the open flight's files failed
  Files files_;
  std::string flight_dir_;
  std::int64_t t0_ns_ = 0;
  std::uint64_t flight_no_ = 0;
  FlightLogStats st_;        // all but dropped_full, under mu_
  std::uint64_t batch_ = 0;  // written since the last flush
  std::thread writer_;
};

}  // namespace skein::daemon
