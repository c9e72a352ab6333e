// Preflight on the wire: the core's checks (core/preflight.hpp) as the JSON the control socket
// sends for `{"cmd":"preflight"}` ({"ok":true,"preflight":{...}}) and in a `start` refused by
// preflight ({"ok":false,"error":"preflight failed: ...","preflight":{...}}), and skeinctl's
// table of it. Schema:
//   { "pass": bool, "failures": string ("" when pass: core::preflight_failures),
//     "checks": [ {"name": string, "drone": string ("" = the fleet), "pass": bool,
//                  "measured": string, "advice": string ("" when pass)} ... ] }
// Not control-loop safe (allocates).
#pragma once

#include <nlohmann/json.hpp>

#include <span>
#include <string>

#include "skein/core/preflight.hpp"

namespace skein::daemon {

/// The schema above.
nlohmann::json preflight_json(std::span<const core::PreflightCheck> checks);

/// A table (check, drone, verdict, measured, advice) of a preflight object as received; with
/// `failed_only` only the failing checks. Missing fields print as "?"; never throws.
std::string format_preflight_table(const nlohmann::json& preflight, bool failed_only = false);

}  // namespace skein::daemon
