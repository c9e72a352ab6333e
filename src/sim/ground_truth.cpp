#include "skein/sim/ground_truth.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace skein::sim {

GroundTruthWriter::GroundTruthWriter(const std::string& path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_)
    throw std::runtime_error("ground truth: cannot open '" + path + "': " + std::strerror(errno));
  std::fputs("time,drone,x,y,z,yaw,vx,vy,vz,motor\n", file_);
}

GroundTruthWriter::~GroundTruthWriter() {
  if (file_) std::fclose(file_);
}

void GroundTruthWriter::write(double t, const std::string& drone, const Body& b) noexcept {
  if (!file_) return;
  std::fprintf(file_, "%.4f,%s,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%s\n", t, drone.c_str(),
               b.pos.x(), b.pos.y(), b.pos.z(), b.yaw, b.vel.x(), b.vel.y(), b.vel.z(),
               motor_name(b.motor));
}

void GroundTruthWriter::flush() noexcept {
  if (file_) std::fflush(file_);
}

}  // namespace skein::sim
