// IPv4 subnets in CIDR notation ("192.168.10.0/24") for the drone discovery sweep
// (tello.discovery): parsing with an error naming what is wrong, and the host addresses a sweep
// visits. Pure; allocates (not control-loop code).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace skein::tello {

/// The largest sweep one subnet may ask for: a /22 (1022 hosts). A /16 swept at the sweep's rate
/// would take minutes and flood a lab network; list several /24s instead.
inline constexpr int kMinSweepPrefix = 22;

struct Subnet {
  std::uint32_t network = 0;  // host byte order, host bits zero
  int prefix = 32;            // 22..32
};

/// "a.b.c.d/p" (p in kMinSweepPrefix..32; host bits must be zero) -> the subnet; else nothing and
/// `error` says what is wrong ("'10.0.0.1/24' has host bits set: did you mean 10.0.0.0/24?").
std::optional<Subnet> parse_cidr(std::string_view text, std::string& error);

/// The addresses a sweep sends to, in order: every host of the subnet (without the network and
/// broadcast addresses for prefixes up to /30; /31 and /32 are all hosts).
std::vector<std::uint32_t> subnet_hosts(const Subnet& s);

/// Dotted-quad text of a host-order address, and back (nothing for a bad text).
std::string ipv4_text(std::uint32_t address);
std::optional<std::uint32_t> parse_ipv4(std::string_view text);

/// Whether `address` lies in `s`.
bool in_subnet(const Subnet& s, std::uint32_t address) noexcept;

}  // namespace skein::tello
