// A tiny pcapng reader for the test captures: SHB, IDB and EPB blocks (little-endian sections),
// Ethernet (optionally one VLAN tag) / IPv4 (unfragmented) / UDP. Other blocks and packets are
// skipped. Test helper only (allocates, throws std::runtime_error on a malformed file).
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace skein::test {

struct UdpDatagram {
  std::uint32_t src_ip = 0, dst_ip = 0;  // host order
  std::uint16_t src_port = 0, dst_port = 0;
  std::vector<std::uint8_t> payload;
};

namespace pcapng_detail {
inline std::uint32_t le32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
inline std::uint16_t le16(const std::uint8_t* p) {
  std::uint16_t v;
  std::memcpy(&v, p, 2);
  return v;
}
inline std::uint16_t be16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] << 8 | p[1]);
}
inline std::uint32_t be32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

// One Ethernet frame -> a UDP datagram, if it is one.
inline bool parse_ethernet(const std::uint8_t* p, std::size_t n, UdpDatagram& out) {
  if (n < 14) return false;
  std::size_t off = 12;
  std::uint16_t type = be16(p + off);
  if (type == 0x8100) {
    if (n < 18) return false;
    off += 4;
    type = be16(p + off);
  }
  off += 2;
  if (type != 0x0800 || n < off + 20) return false;
  const std::uint8_t* ip = p + off;
  const std::size_t ihl = static_cast<std::size_t>(ip[0] & 0x0f) * 4;
  if ((ip[0] >> 4) != 4 || ihl < 20 || n < off + ihl + 8) return false;
  const std::size_t total = be16(ip + 2);
  const std::uint16_t frag = be16(ip + 6);
  if (ip[9] != 17 || (frag & 0x3fff) != 0) return false;  // UDP, not fragmented
  if (total < ihl + 8 || off + total > n) return false;
  const std::uint8_t* udp = ip + ihl;
  const std::size_t ulen = be16(udp + 4);
  if (ulen < 8 || ulen > total - ihl) return false;
  out.src_ip = be32(ip + 12);
  out.dst_ip = be32(ip + 16);
  out.src_port = be16(udp);
  out.dst_port = be16(udp + 2);
  out.payload.assign(udp + 8, udp + ulen);
  return true;
}
}  // namespace pcapng_detail

/// Every UDP datagram in the file, in capture order.
inline std::vector<UdpDatagram> read_pcapng_udp(const std::string& path) {
  using namespace pcapng_detail;
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("pcapng: cannot open " + path);
  const std::vector<std::uint8_t> d((std::istreambuf_iterator<char>(f)),
                                    std::istreambuf_iterator<char>());
  std::vector<UdpDatagram> out;
  std::vector<std::uint16_t> link_types;  // per interface of the current section
  std::size_t pos = 0;
  while (pos + 12 <= d.size()) {
    const std::uint32_t type = le32(&d[pos]);
    const std::uint32_t len = le32(&d[pos + 4]);
    if (len < 12 || len % 4 != 0 || pos + len > d.size())
      throw std::runtime_error("pcapng: bad block length at " + std::to_string(pos));
    const std::uint8_t* body = &d[pos + 8];
    const std::size_t body_len = len - 12;
    if (type == 0x0A0D0D0A) {  // section header
      if (body_len < 4 || le32(body) != 0x1A2B3C4D)
        throw std::runtime_error("pcapng: only little-endian sections are supported");
      link_types.clear();
    } else if (type == 1) {  // interface description
      if (body_len < 8) throw std::runtime_error("pcapng: short IDB");
      link_types.push_back(le16(body));
    } else if (type == 6) {  // enhanced packet
      if (body_len < 20) throw std::runtime_error("pcapng: short EPB");
      const std::uint32_t iface = le32(body);
      const std::uint32_t cap = le32(body + 12);
      if (cap > body_len - 20) throw std::runtime_error("pcapng: EPB overruns its block");
      if (iface < link_types.size() && link_types[iface] == 1) {  // LINKTYPE_ETHERNET
        UdpDatagram u;
        if (parse_ethernet(body + 20, cap, u)) out.push_back(std::move(u));
      }
    }
    pos += len;
  }
  return out;
}

}  // namespace skein::test
