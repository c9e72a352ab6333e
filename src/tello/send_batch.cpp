// SendBatch (see send_batch.hpp).
#include "skein/tello/send_batch.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace skein::tello {

SendBatch::SendBatch(int fd, std::size_t capacity, std::size_t max_bytes)
    : fd_(fd),
      max_bytes_(max_bytes),
      bytes_(std::max<std::size_t>(capacity, 1) * max_bytes),
      to_(std::max<std::size_t>(capacity, 1)),
      iov_(to_.size()),
      msgs_(to_.size()) {
  if (max_bytes == 0) throw std::invalid_argument("SendBatch: max_bytes must be > 0");
}

void SendBatch::add(std::uint32_t ipv4, std::uint16_t port, std::string_view d) noexcept {
  if (d.empty() || d.size() > max_bytes_) {
    ++stats_.errors;
    return;
  }
  if (count_ == to_.size()) flush();
  const std::size_t k = count_++;
  char* slot = bytes_.data() + k * max_bytes_;
  std::memcpy(slot, d.data(), d.size());
  sockaddr_in& a = to_[k];
  a = sockaddr_in{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(ipv4);
  iov_[k] = iovec{slot, d.size()};
  msghdr& h = msgs_[k].msg_hdr;
  h = msghdr{};
  h.msg_name = &a;
  h.msg_namelen = sizeof a;
  h.msg_iov = &iov_[k];
  h.msg_iovlen = 1;
}

std::size_t SendBatch::flush() noexcept {
  std::size_t calls = 0, next = 0;
  while (next < count_) {
    const auto n = static_cast<unsigned>(std::min(kChunk, count_ - next));
    const int sent = ::sendmmsg(fd_, &msgs_[next], n, MSG_DONTWAIT);
    ++calls;
    if (sent > 0) {
      stats_.datagrams += static_cast<std::uint64_t>(sent);
      next += static_cast<std::size_t>(sent);
    } else if (sent < 0 && errno == EINTR) {
      continue;
    } else {  // the first of the rest was refused: drop it, send the others
      ++stats_.errors;
      ++next;
    }
  }
  stats_.syscalls += calls;
  count_ = 0;
  return calls;
}

}  // namespace skein::tello
