// SendBatch over real loopback sockets: receivers on 127.0.46.x at ephemeral ports (this file's
// own addresses); the batch's socket on 127.0.46.1. Receives are bounded polls, never timing.
#include <catch2/catch.hpp>

#include <boost/asio.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fleet_io_test.hpp"
#include "skein/tello/send_batch.hpp"

using namespace skein;
using boost::asio::ip::udp;

namespace {

struct Receiver {
  boost::asio::io_context io;
  udp::socket s{io};
  explicit Receiver(const std::string& ip) {
    s.open(udp::v4());
    s.bind(udp::endpoint(boost::asio::ip::make_address_v4(ip), 0));
    s.non_blocking(true);
  }
  std::uint32_t address() const { return s.local_endpoint().address().to_v4().to_uint(); }
  std::uint16_t port() const { return s.local_endpoint().port(); }
  std::optional<std::string> receive() {
    char buf[600];
    std::optional<std::string> got;
    test::wait_for([&] {
      boost::system::error_code ec;
      udp::endpoint from;
      const std::size_t n = s.receive_from(boost::asio::buffer(buf), from, 0, ec);
      if (ec) return false;
      got = std::string(buf, n);
      return true;
    });
    return got;
  }
  bool nothing_queued() {
    boost::system::error_code ec;
    return s.available(ec) == 0;
  }
};

struct Sender {
  boost::asio::io_context io;
  udp::socket s{io};
  Sender() {
    s.open(udp::v4());
    s.bind(udp::endpoint(boost::asio::ip::make_address_v4("127.0.46.1"), 0));
    s.non_blocking(true);
  }
};

}  // namespace

TEST_CASE("send_batch: one sendmmsg sends every queued datagram, each to its own address") {
  Sender tx;
  std::vector<std::unique_ptr<Receiver>> rx;
  for (int i = 0; i < 5; ++i)
    rx.push_back(std::make_unique<Receiver>("127.0.46." + std::to_string(10 + i)));
  tello::SendBatch batch(tx.s.native_handle(), 8, 64);
  for (int i = 0; i < 5; ++i)
    batch.add(rx[i]->address(), rx[i]->port(), "rc " + std::to_string(i) + " 0 0 0");
  CHECK(batch.queued() == 5);
  CHECK(batch.flush() == 1);
  CHECK(batch.queued() == 0);
  for (int i = 0; i < 5; ++i) CHECK(rx[i]->receive() == "rc " + std::to_string(i) + " 0 0 0");
  CHECK(batch.stats().datagrams == 5);
  CHECK(batch.stats().syscalls == 1);
  CHECK(batch.stats().errors == 0);
  CHECK(batch.flush() == 0);  // nothing queued: no syscall
  CHECK(batch.stats().syscalls == 1);
}

TEST_CASE("send_batch: a full batch flushes itself, and more than a chunk takes more calls") {
  Sender tx;
  Receiver r("127.0.46.20");
  SECTION("capacity 3: the fourth add sends the first three, in order") {
    tello::SendBatch batch(tx.s.native_handle(), 3, 16);
    for (int i = 0; i < 5; ++i) batch.add(r.address(), r.port(), "d" + std::to_string(i));
    CHECK(batch.stats().syscalls == 1);
    CHECK(batch.queued() == 2);
    batch.flush();
    for (int i = 0; i < 5; ++i) CHECK(r.receive() == "d" + std::to_string(i));
    CHECK(batch.stats().datagrams == 5);
  }
  SECTION("1200 queued: ceil(1200 / kChunk) calls, kChunk the kernel's UIO_MAXIOV") {
    // A tick's rc to 1000 drones is one call; past 1024 a second one. Six receivers, 200 each:
    // one socket's receive buffer holds only about 256 small ones.
    STATIC_REQUIRE(tello::SendBatch::kChunk == 1024);
    Receiver r2("127.0.46.21"), r3("127.0.46.22"), r4("127.0.46.23"), r5("127.0.46.24"),
        r6("127.0.46.25");
    Receiver* to[] = {&r, &r2, &r3, &r4, &r5, &r6};
    tello::SendBatch batch(tx.s.native_handle(), 1200, 16);
    for (int i = 0; i < 1200; ++i)
      batch.add(to[i % 6]->address(), to[i % 6]->port(), std::to_string(i));
    const std::size_t calls = batch.flush();
    CHECK(calls == 2);
    CHECK(batch.stats().datagrams == 1200);
    int got = 0;
    while (got < 1200 && to[got % 6]->receive() == std::to_string(got)) ++got;
    CHECK(got == 1200);
  }
}

TEST_CASE("send_batch: a refused datagram is counted and skipped, and the rest still go") {
  Sender tx;
  Receiver a("127.0.46.30"), b("127.0.46.31");
  tello::SendBatch batch(tx.s.native_handle(), 8, 8);
  batch.add(a.address(), a.port(), "first");
  batch.add(a.address(), 0, "port0");  // the kernel refuses port 0 (EINVAL)
  batch.add(b.address(), b.port(), "third");
  batch.add(b.address(), b.port(), "");           // empty: refused before the kernel
  batch.add(b.address(), b.port(), "ninebytes");  // longer than max_bytes (8)
  CHECK(batch.queued() == 3);
  batch.flush();
  CHECK(a.receive() == "first");
  CHECK(b.receive() == "third");
  CHECK(a.nothing_queued());
  CHECK(b.nothing_queued());
  CHECK(batch.stats().datagrams == 2);
  CHECK(batch.stats().errors == 3);
}
