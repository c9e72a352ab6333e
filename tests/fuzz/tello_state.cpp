// Fuzz target: the Tello state-string parser (tello/sdk.hpp parse_state) on any datagram.
// Properties: the verdict is "some known field parsed"; only known field bits are set; absent
// fields keep 0; floating fields are finite; the counters never exceed the number of ';'-separated
// tokens; a second parse of the same bytes gives the same sample (no hidden state).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <tuple>

#include "skein/tello/sdk.hpp"
#include "tests/fuzz/check.hpp"

using skein::tello::StateField;
using skein::tello::StateSample;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  StateSample s;
  s.bat = 12345;  // parse_state must reset `out` whatever it held
  const bool ok = skein::tello::parse_state(bytes, s);
  FUZZ_CHECK(ok == (s.present != 0));
  FUZZ_CHECK((s.present >> skein::tello::kStateFieldCount) == 0);

  std::size_t tokens = 1;
  for (char c : bytes) tokens += c == ';';
  FUZZ_CHECK(std::size_t{s.unknown_keys} + s.bad_fields +
                 static_cast<std::size_t>(__builtin_popcount(s.present)) <=
             tokens);

  for (double v : {s.baro, s.agx, s.agy, s.agz}) FUZZ_CHECK(std::isfinite(v));
  if (!s.has(StateField::bat)) FUZZ_CHECK(s.bat == 0);
  if (!s.has(StateField::mpry)) FUZZ_CHECK(s.mpry[0] == 0 && s.mpry[1] == 0 && s.mpry[2] == 0);
  if (!s.has(StateField::baro)) FUZZ_CHECK(s.baro == 0.0);
  for (std::size_t i = 0; i < skein::tello::kStateFieldCount; ++i)
    FUZZ_CHECK(!skein::tello::state_field_name(static_cast<StateField>(i)).empty());

  StateSample again;
  FUZZ_CHECK(skein::tello::parse_state(bytes, again) == ok);
  // Field by field (the struct has padding).
  FUZZ_CHECK(again.present == s.present && again.unknown_keys == s.unknown_keys &&
             again.bad_fields == s.bad_fields);
  const auto fields = [](const StateSample& t) {
    return std::tuple{t.mid,  t.x,   t.y,    t.z,    t.mpry[0], t.mpry[1], t.mpry[2], t.pitch,
                      t.roll, t.yaw, t.vgx,  t.vgy,  t.vgz,     t.templ,   t.temph,   t.tof,
                      t.h,    t.bat, t.baro, t.time, t.agx,     t.agy,     t.agz};
  };
  FUZZ_CHECK(fields(again) == fields(s));
  return 0;
}
