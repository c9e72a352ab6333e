// This process's threads as the kernel lists them (/proc/self/task): their ids and names, and
// which ones a call started (issue 15: the DDS bridge gives Cyclone's own threads its nice).
// Not control-loop safe (reads /proc, allocates), except added_threads, which is pure.
#pragma once

#include <string>
#include <vector>

namespace skein::rt {

/// Kernel thread ids of this process, ascending (/proc/self/task). Not control-loop safe.
std::vector<long> thread_ids();

/// One thread's name (/proc/self/task/<tid>/comm, e.g. "skein-loop", "gc"; "" when it is gone).
/// Not control-loop safe.
std::string thread_name(long tid);

/// The ids in `after` that are not in `before` (both ascending, as thread_ids gives them), in
/// order: the threads started between the two listings. Pure. Not control-loop safe (allocates).
std::vector<long> added_threads(const std::vector<long>& before, const std::vector<long>& after);

}  // namespace skein::rt
