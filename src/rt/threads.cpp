// This process's threads (see threads.hpp).
#include "skein/rt/threads.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace skein::rt {

std::vector<long> thread_ids() {
  std::vector<long> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/task", ec))
    out.push_back(std::strtol(e.path().filename().c_str(), nullptr, 10));
  std::sort(out.begin(), out.end());
  return out;
}

std::string thread_name(long tid) {
  std::ifstream f("/proc/self/task/" + std::to_string(tid) + "/comm");
  std::string s;
  std::getline(f, s);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

std::vector<long> added_threads(const std::vector<long>& before, const std::vector<long>& after) {
  std::vector<long> out;
  std::set_difference(after.begin(), after.end(), before.begin(), before.end(),
                      std::back_inserter(out));
  return out;
}

}  // namespace skein::rt
