// Fuzz target: the Tello reply classifier (tello/sdk.hpp parse_reply) on any datagram.
// Properties: the text view lies inside the input and has no surrounding whitespace; garbage
// has empty text; non-garbage is all printable; a number is only claimed for value replies and
// is finite; the classification is case-blind for ok/error/unknown command (re-parsing an
// upper-cased copy gives the same kind).
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "skein/tello/sdk.hpp"
#include "tests/fuzz/check.hpp"

using skein::tello::ReplyKind;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const skein::tello::Reply r = skein::tello::parse_reply(bytes);
  FUZZ_CHECK(!skein::tello::reply_kind_name(r.kind).empty());
  if (!r.text.empty()) {
    FUZZ_CHECK(r.text.data() >= bytes.data() &&
               r.text.data() + r.text.size() <= bytes.data() + bytes.size());
    for (char c : {r.text.front(), r.text.back()})
      FUZZ_CHECK(c != ' ' && c != '\t' && c != '\r' && c != '\n');
  }
  if (r.kind == ReplyKind::garbage) FUZZ_CHECK(r.text.empty());
  if (r.kind != ReplyKind::garbage)
    for (char c : r.text) FUZZ_CHECK(static_cast<unsigned char>(c) >= 0x20 && c != 0x7f);
  if (r.has_number) {
    FUZZ_CHECK(r.kind == ReplyKind::value);
    FUZZ_CHECK(std::isfinite(r.number));
  } else {
    FUZZ_CHECK(r.number == 0.0);
  }
  // A unit only after a number; an error kind exactly for error replies.
  if (!r.unit.empty()) FUZZ_CHECK(r.has_number);
  FUZZ_CHECK((r.error != skein::tello::ErrorKind::none) ==
             (r.kind == ReplyKind::error || r.kind == ReplyKind::unknown_command));
  FUZZ_CHECK(!skein::tello::error_kind_name(r.error).empty());
  double cm = 0.0;
  if (skein::tello::length_cm(r, cm)) FUZZ_CHECK(std::isfinite(cm));
  int lo = 0, hi = 0;
  if (skein::tello::parse_temperature(r.text, lo, hi)) FUZZ_CHECK(lo <= hi);
  if (r.kind == ReplyKind::ok || r.kind == ReplyKind::error ||
      r.kind == ReplyKind::unknown_command) {
    std::string upper(bytes);
    for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    FUZZ_CHECK(skein::tello::parse_reply(upper).kind == r.kind);
  }
  return 0;
}
