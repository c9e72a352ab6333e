// How a drone's configured mocap body is bound to the stream: written by the mocap receiver
// thread (through mocap::PoseBuffer, lock-free), read by the control loop every tick and handed
// to core::Supervisor, which refuses `start` unless every drone is bound. Trivially copyable
// (it travels through a seqlock); control-loop safe: no allocation anywhere here.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

namespace skein::core {

// `waiting` is the zero value: a zeroed seqlock slot, an out-of-range read and a default
// BindingState all read as not bound, so nothing flies on a binding nobody wrote.
enum class BindState : std::uint8_t {
  waiting,  // no model definitions yet (NatNet), or the server has not named the tracker (VRPN)
  bound_by_name,  // body_name found in the model definitions, or named by the server (VRPN)
  bound_by_id,    // body_id found in the model definitions
  name_missing,   // body_name is not in the definitions
  id_missing,     // body_id is not in the definitions
  disagree,       // body_id and body_name both given, and the definitions give the id another name
  shared_id,      // another drone's binding resolves to the same streaming id: both are unbound
};

const char* to_string(BindState s) noexcept;

struct BindingState {
  static constexpr std::size_t kNameBytes = 64;  // names longer than 63 bytes are cut in messages
  BindState state = BindState::waiting;
  std::int32_t id = -1;  // the configured body_id, or the bound (shared) streaming id
  std::array<char, kNameBytes> name{};  // the configured body name ("" = bound by body_id alone)
  // disagree: the id's name in the definitions; shared_id: the other binding's configured name
  // ("" = the other binds by body_id alone).
  std::array<char, kNameBytes> defined_name{};
  bool tracker = false;  // a VRPN tracker: `waiting` means the server has not named it yet

  bool bound() const noexcept {
    return state == BindState::bound_by_name || state == BindState::bound_by_id;
  }
  /// The same binding outcome (state, id, the other name): what a change is logged on.
  bool same_as(const BindingState& o) const noexcept {
    return state == o.state && id == o.id && defined_name == o.defined_name;
  }
  /// Copies `s` into a fixed name field, cut to 63 bytes, NUL-terminated. No allocation.
  static void set(std::array<char, kNameBytes>& field, std::string_view s) noexcept {
    const std::size_t n = s.size() < kNameBytes - 1 ? s.size() : kNameBytes - 1;
    field.fill('\0');
    std::memcpy(field.data(), s.data(), n);
  }
};

/// "mocap body 'uav2' is not in the server's model definitions", ... for a drone whose binding is
/// not bound (an empty string for a bound one). Written into `out` (NUL-terminated, truncated).
/// Control-loop safe.
void describe(const BindingState& b, char* out, std::size_t size) noexcept;

}  // namespace skein::core
