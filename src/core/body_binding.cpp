#include "skein/core/body_binding.hpp"

#include "skein/core/names.hpp"

#include <cstdio>

namespace skein::core {

const char* to_string(BindState s) noexcept {
  return name_of(kBindStateNames, s).data();  // core/names.hpp
}

void describe(const BindingState& b, char* out, std::size_t size) noexcept {
  if (size == 0) return;
  const char* name = b.name.data();
  switch (b.state) {
    case BindState::bound_by_name:
    case BindState::bound_by_id:
      out[0] = '\0';
      return;
    case BindState::waiting:
      if (b.tracker)
        std::snprintf(out, size, "waiting for the server to name tracker '%s'", name);
      else if (name[0] == '\0')
        std::snprintf(out, size, "mocap body_id %d: no model definitions from the server yet",
                      static_cast<int>(b.id));
      else
        std::snprintf(out, size, "mocap body '%s': no model definitions from the server yet", name);
      return;
    case BindState::name_missing:
      std::snprintf(out, size, "mocap body '%s' is not in the server's model definitions", name);
      return;
    case BindState::id_missing:
      std::snprintf(out, size, "mocap body_id %d is not in the server's model definitions",
                    static_cast<int>(b.id));
      return;
    case BindState::disagree:
      std::snprintf(out, size, "mocap body_id %d is '%s' in the definitions, not '%s'",
                    static_cast<int>(b.id), b.defined_name.data(), name);
      return;
    case BindState::shared_id: {
      char other[96];
      if (b.defined_name[0] == '\0')
        std::snprintf(other, sizeof other, "another drone's body_id");
      else
        std::snprintf(other, sizeof other, "another drone's body '%s'", b.defined_name.data());
      if (name[0] == '\0')
        std::snprintf(out, size, "mocap body_id %d is also named by %s (one body, two drones)",
                      static_cast<int>(b.id), other);
      else
        std::snprintf(out, size,
                      "mocap body '%s' has streaming id %d, which %s also names (one body, two "
                      "drones)",
                      name, static_cast<int>(b.id), other);
      return;
    }
  }
  out[0] = '\0';
}

}  // namespace skein::core
