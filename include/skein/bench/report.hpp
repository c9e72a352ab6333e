// The bench's report: the text table (parse costs, scale, latency, loop, the machine's load and
// every target with PASS/FAIL) from the --json document, which gains its "targets" array here.
// Not control-loop safe.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skein/bench/sections.hpp"

namespace skein::bench {

/// The table of `out` and `targets`; sets out["targets"].
std::string report(nlohmann::json& out, const std::vector<Target>& targets);

}  // namespace skein::bench
