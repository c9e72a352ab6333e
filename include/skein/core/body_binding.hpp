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

enum class BindState : std::uint8_t {
  bound_by_name,  // body_name found in the model definitions (or a backend that binds by name)
  bound_by_id,    // body_id found in the model definitions
  waiting,        // no model definitions from the server yet
  name_missing,   // body_name is not in the definitions
  id_missing,     // body_id is not in the definitions
  disagree,       // body_id and body_name both given, and the definitions give the id another name
};

const char* to_string(BindState s) noexcept;

struct BindingState {
  static constexpr std::size_t kNameBytes = 64;  // names longer than 63 bytes are cut in messages
  BindState state = BindState::bound_by_name;
  std::int32_t id = -1;                         // the configured body_id, or the bound streaming id
  std::array<char, kNameBytes> name{};          // the configured body name
  std::array<char, kNameBytes> defined_name{};  // disagree: the id's name in the definitions

  bool bound() const noexcept {
    return state == BindState::bound_by_name || state == BindState::bound_by_id;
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
