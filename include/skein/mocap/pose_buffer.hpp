// The lock-free pose buffer between the mocap receiver thread (the one writer) and the control
// loop (and any other reader): one seqlock slot per rigid body, latest value, fixed capacity set
// at construction, no allocation afterwards.
#pragma once

#include <cstdint>
#include <memory>

#include "skein/core/body_binding.hpp"
#include "skein/core/geometry.hpp"
#include "skein/rt/seqlock.hpp"

namespace skein::mocap {

/// One rigid body's latest sample, already converted to Skein's Z-up world (metres).
/// Trivially copyable: it travels through a seqlock.
struct BodySample {
  double x = 0, y = 0, z = 0;             // position, m
  double qx = 0, qy = 0, qz = 0, qw = 1;  // orientation
  std::int64_t capture_ns = 0;            // mocap capture time on CLOCK_MONOTONIC (estimated), ns
  std::int64_t receive_ns = 0;            // datagram arrival on CLOCK_MONOTONIC, ns
  std::uint32_t frame = 0;                // mocap frame number
  bool valid = false;                     // tracking valid (false: occluded/lost, pose not usable)
};

/// The sample for a pose already converted to the Z-up world (core::pose_from_mocap): the one
/// place every mocap backend fills a BodySample. Cheap, never allocates.
inline BodySample make_sample(const core::Pose& p, std::int64_t receive_ns, std::int64_t capture_ns,
                              std::uint32_t frame, bool valid) noexcept {
  BodySample s;
  s.x = p.position.x();
  s.y = p.position.y();
  s.z = p.position.z();
  s.qx = p.orientation.x();
  s.qy = p.orientation.y();
  s.qz = p.orientation.z();
  s.qw = p.orientation.w();
  s.receive_ns = receive_ns;
  s.capture_ns = capture_ns;
  s.frame = frame;
  s.valid = valid;
  return s;
}

class PoseBuffer {
 public:
  /// Allocates `capacity` slots. Not control-loop safe (allocates).
  explicit PoseBuffer(std::size_t capacity)
      : slots_(std::make_unique<rt::Seqlock<BodySample>[]>(capacity)),
        bindings_(std::make_unique<rt::Seqlock<core::BindingState>[]>(capacity)),
        capacity_(capacity) {}

  std::size_t capacity() const noexcept { return capacity_; }

  /// Writer (mocap thread) only. Out-of-range slots are ignored. Wait-free.
  void write(std::size_t slot, const BodySample& s) noexcept {
    if (slot < capacity_) slots_[slot].store(s);
  }

  /// Any thread. Returns the latest sample of `slot` (a default, invalid sample if never
  /// written or out of range). Lock-free; control-loop safe.
  BodySample read(std::size_t slot) const noexcept {
    if (slot >= capacity_) return {};
    return slots_[slot].load();
  }

  /// Writer (mocap thread) only: how `slot`'s body is bound. Until a backend writes one (NatNet
  /// and VRPN do from their constructors), and for out-of-range slots, reads give a default
  /// BindingState: `waiting`, not bound. Wait-free.
  void write_binding(std::size_t slot, const core::BindingState& b) noexcept {
    if (slot < capacity_) bindings_[slot].store(b);
  }

  /// Any thread: the latest binding of `slot`. Lock-free; control-loop safe.
  core::BindingState read_binding(std::size_t slot) const noexcept {
    if (slot >= capacity_) return {};
    return bindings_[slot].load();
  }

  /// Number of writes to `slot` so far (cheap).
  std::uint64_t version(std::size_t slot) const noexcept {
    return slot < capacity_ ? slots_[slot].version() : 0;
  }

 private:
  std::unique_ptr<rt::Seqlock<BodySample>[]> slots_;
  std::unique_ptr<rt::Seqlock<core::BindingState>[]> bindings_;
  std::size_t capacity_;
};

}  // namespace skein::mocap
