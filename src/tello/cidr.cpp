#include "skein/tello/cidr.hpp"

#include <charconv>

namespace skein::tello {

namespace {

std::uint32_t mask_of(int prefix) noexcept {
  return prefix == 0 ? 0u : ~std::uint32_t{0} << (32 - prefix);
}

}  // namespace

std::optional<std::uint32_t> parse_ipv4(std::string_view text) {
  std::uint32_t out = 0;
  std::size_t pos = 0;
  for (int part = 0; part < 4; ++part) {
    if (part > 0) {
      if (pos >= text.size() || text[pos] != '.') return std::nullopt;
      ++pos;
    }
    const std::size_t start = pos;
    while (pos < text.size() && text[pos] >= '0' && text[pos] <= '9') ++pos;
    if (pos == start || pos - start > 3) return std::nullopt;
    if (pos - start > 1 && text[start] == '0') return std::nullopt;  // no octal-looking parts
    unsigned v = 0;
    std::from_chars(text.data() + start, text.data() + pos, v);
    if (v > 255) return std::nullopt;
    out = (out << 8) | v;
  }
  if (pos != text.size()) return std::nullopt;
  return out;
}

std::string ipv4_text(std::uint32_t a) {
  return std::to_string(a >> 24) + "." + std::to_string((a >> 16) & 255) + "." +
         std::to_string((a >> 8) & 255) + "." + std::to_string(a & 255);
}

std::optional<Subnet> parse_cidr(std::string_view text, std::string& error) {
  const std::string shown(text);
  const std::size_t slash = text.find('/');
  if (slash == std::string_view::npos) {
    error = "'" + shown + "' is not a subnet: expected a.b.c.d/prefix (e.g. 192.168.10.0/24)";
    return std::nullopt;
  }
  const auto addr = parse_ipv4(text.substr(0, slash));
  if (!addr) {
    error = "'" + shown + "': '" + std::string(text.substr(0, slash)) + "' is not an IPv4 address";
    return std::nullopt;
  }
  const std::string_view p = text.substr(slash + 1);
  int prefix = -1;
  const auto [end, ec] = std::from_chars(p.data(), p.data() + p.size(), prefix);
  if (p.empty() || ec != std::errc() || end != p.data() + p.size() || prefix < 0 || prefix > 32) {
    error = "'" + shown + "': the prefix must be a number 0..32";
    return std::nullopt;
  }
  if (prefix < kMinSweepPrefix) {
    error = "'" + shown + "': a /" + std::to_string(prefix) + " is too large to sweep (at most /" +
            std::to_string(kMinSweepPrefix) + ", 1022 hosts: list several /24s instead)";
    return std::nullopt;
  }
  const std::uint32_t net = *addr & mask_of(prefix);
  if (net != *addr) {
    error = "'" + shown + "' has host bits set: did you mean " + ipv4_text(net) + "/" +
            std::to_string(prefix) + "?";
    return std::nullopt;
  }
  return Subnet{net, prefix};
}

std::vector<std::uint32_t> subnet_hosts(const Subnet& s) {
  const std::uint64_t size = std::uint64_t{1} << (32 - s.prefix);
  std::vector<std::uint32_t> out;
  const bool edges = s.prefix <= 30;  // network and broadcast addresses are no hosts
  for (std::uint64_t i = edges ? 1 : 0; i < (edges ? size - 1 : size); ++i)
    out.push_back(s.network + static_cast<std::uint32_t>(i));
  return out;
}

bool in_subnet(const Subnet& s, std::uint32_t address) noexcept {
  return (address & mask_of(s.prefix)) == s.network;
}

}  // namespace skein::tello
