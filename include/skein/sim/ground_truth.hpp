// The simulated lab's ground truth: one CSV row per drone per physics step,
// `time,drone,x,y,z,yaw,vx,vy,vz,motor` (s, name, m Z-up world, rad CCW, m/s, motor state name).
// Buffered stdio; never used in a control loop (the sim's physics tick is not one).
#pragma once

#include <cstdio>
#include <string>

#include "skein/sim/world.hpp"

namespace skein::sim {

class GroundTruthWriter {
 public:
  GroundTruthWriter() = default;
  /// Opens (truncates) `path` and writes the header. Throws std::runtime_error naming the path.
  explicit GroundTruthWriter(const std::string& path);
  ~GroundTruthWriter();
  GroundTruthWriter(const GroundTruthWriter&) = delete;
  GroundTruthWriter& operator=(const GroundTruthWriter&) = delete;

  bool is_open() const noexcept { return file_ != nullptr; }
  /// Appends one row. No-op when not open.
  void write(double time, const std::string& drone, const Body& b) noexcept;
  void flush() noexcept;

 private:
  std::FILE* file_ = nullptr;
};

}  // namespace skein::sim
