// This process's threads (rt/threads.hpp): the listing, names, and which ones a call started.
#include <catch2/catch.hpp>

#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "skein/rt/realtime.hpp"
#include "skein/rt/threads.hpp"

using namespace skein::rt;

TEST_CASE("added_threads: the ids after that were not before - in order") {
  CHECK(added_threads({}, {}).empty());
  CHECK(added_threads({1, 2, 3}, {1, 2, 3}).empty());
  CHECK(added_threads({}, {4, 7}) == std::vector<long>{4, 7});
  CHECK(added_threads({1, 5}, {1, 2, 5, 9}) == std::vector<long>{2, 9});
  // A thread gone meanwhile is not "added"; one that came and went is not seen.
  CHECK(added_threads({1, 5, 8}, {1, 9}) == std::vector<long>{9});
}

TEST_CASE("thread_ids and thread_name: a thread started between two listings is the added one") {
  // A runtime may start a thread of its own at the process's first thread (TSan's background
  // thread, seen in CI's tsan stage): one thread started and joined first, so it is in `before`.
  std::thread([] {}).join();
  const std::vector<long> before = thread_ids();
  REQUIRE(std::is_sorted(before.begin(), before.end()));
  REQUIRE(std::find(before.begin(), before.end(), this_thread_id()) != before.end());
  std::atomic<long> tid{0};
  std::atomic<bool> done{false};
  std::thread t([&] {
    tid = this_thread_id();
    while (!done) std::this_thread::yield();
  });
  set_thread_name(t.native_handle(), "rt-threads-test");
  while (tid == 0) std::this_thread::yield();
  const std::vector<long> added = added_threads(before, thread_ids());
  const std::string name = thread_name(tid);
  done = true;
  t.join();
  REQUIRE(added == std::vector<long>{tid.load()});
  CHECK(name == "rt-threads-test");  // read while it ran
  CHECK(thread_name(tid) == "");     // gone after the join
  CHECK(thread_name(this_thread_id()) != "");
}
