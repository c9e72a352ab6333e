// Fuzz target: the control-socket request parser (daemon/control_socket.hpp parse_request), one
// JSON line from any local client. Properties: never throws; an error is a non-empty message
// and error_reply() turns it into one valid JSON line {"ok":false,"error":...}; an accepted
// request is one of the known commands, its string arguments NUL-terminated inside their fields,
// and the same request rebuilt from the parsed fields parses to the same thing.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <variant>

#include "skein/daemon/control_socket.hpp"
#include "tests/fuzz/check.hpp"

namespace d = skein::daemon;
using nlohmann::json;

namespace {

template <std::size_t N>
std::string_view field(const char (&f)[N]) {
  const void* nul = std::memchr(f, 0, N);
  FUZZ_CHECK(nul != nullptr);
  return {f, static_cast<std::size_t>(static_cast<const char*>(nul) - f)};
}

// The request line that should parse to `p` (the canonical form of an accepted request).
std::string rebuild(const d::ParsedRequest& p) {
  json j;
  if (p.kind == d::ParsedRequest::Kind::status) return R"({"cmd":"status"})";
  if (p.kind == d::ParsedRequest::Kind::preflight) return R"({"cmd":"preflight"})";
  if (p.kind == d::ParsedRequest::Kind::reload) return R"({"cmd":"reload"})";
  const std::string arg(field(p.op.arg)), arg2(field(p.op.arg2));
  switch (p.op.kind) {
    case d::OpKind::start:
      j = {{"cmd", "start"}, {"formation", arg}, {"trajectory", arg2}};
      break;
    case d::OpKind::stop:
      j = {{"cmd", "stop"}};
      break;
    case d::OpKind::formation:
      j = {{"cmd", "formation"}, {"name", arg}};
      break;
    case d::OpKind::trajectory:
      j = {{"cmd", "trajectory"}, {"name", arg}};
      break;
    case d::OpKind::hold:
      j = {{"cmd", "hold"}};
      break;
    case d::OpKind::land:
      j = {{"cmd", "land"}, {"drone", arg}};
      break;
    case d::OpKind::emergency:
      j = {{"cmd", "emergency"}, {"confirm", true}};
      break;
    case d::OpKind::identify:
      j = {{"cmd", "identify"}, {"drones", arg}, {"axes", arg2}};
      break;
    case d::OpKind::reload:
      FUZZ_CHECK(false && "a reload op outside Kind::reload");
  }
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

bool same(const d::ParsedRequest& a, const d::ParsedRequest& b) {
  return a.kind == b.kind && (a.kind != d::ParsedRequest::Kind::op ||
                              (a.op.kind == b.op.kind && field(a.op.arg) == field(b.op.arg) &&
                               field(a.op.arg2) == field(b.op.arg2)));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  auto parsed = d::parse_request(line);  // "Never throws": an escaping exception aborts here
  if (const auto* err = std::get_if<std::string>(&parsed)) {
    FUZZ_CHECK(!err->empty());
    const std::string reply = d::error_reply(*err);
    FUZZ_CHECK(reply.find('\n') == std::string::npos);
    const json j = json::parse(reply, nullptr, false);
    FUZZ_CHECK(!j.is_discarded() && j.is_object() && j.size() == 2);
    FUZZ_CHECK(j.contains("ok") && j["ok"] == false);
    FUZZ_CHECK(j.contains("error") && j["error"].is_string() &&
               !j["error"].get<std::string>().empty());
    return 0;
  }
  const auto& req = std::get<d::ParsedRequest>(parsed);
  field(req.op.arg);  // NUL-terminated inside the field
  field(req.op.arg2);
  FUZZ_CHECK(req.op.new_config == nullptr);
  const std::string again = rebuild(req);
  auto reparsed = d::parse_request(again);
  const auto* r2 = std::get_if<d::ParsedRequest>(&reparsed);
  if (r2 == nullptr) std::fprintf(stderr, "rebuilt %s refused\n", again.c_str());
  FUZZ_CHECK(r2 != nullptr && same(req, *r2));
  return 0;
}
