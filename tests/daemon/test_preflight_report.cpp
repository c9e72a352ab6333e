// Preflight on the wire: the JSON of the checks and skeinctl's table of it (preflight_report.hpp).
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "skein/daemon/preflight_report.hpp"

using skein::core::PreflightCheck;
using skein::daemon::format_preflight_table;
using skein::daemon::preflight_json;

namespace {
std::vector<PreflightCheck> two_checks(bool battery_ok) {
  PreflightCheck a{"link", "uav1", true, "ok", "", false};
  PreflightCheck b{"battery",
                   "uav2",
                   battery_ok,
                   battery_ok ? "87 % >= 20 %" : "12 % < 20 %",
                   battery_ok ? "" : "charge or swap the battery",
                   false};
  PreflightCheck c{"up_axis", "", true, "3 of 3 bodies on the floor and level as Z-up", "", false};
  return {a, b, c};
}
}  // namespace

TEST_CASE("preflight report: JSON carries every check, the verdict and the failures line") {
  const auto j = preflight_json(two_checks(false));
  CHECK(j["pass"] == false);
  CHECK(j["failures"] == "battery uav2: 12 % < 20 % (charge or swap the battery)");
  REQUIRE(j["checks"].size() == 3);
  CHECK(j["checks"][1] == nlohmann::json{{"name", "battery"},
                                         {"drone", "uav2"},
                                         {"pass", false},
                                         {"measured", "12 % < 20 %"},
                                         {"advice", "charge or swap the battery"}});
  const auto ok = preflight_json(two_checks(true));
  CHECK(ok["pass"] == true);
  CHECK(ok["failures"] == "");
}

TEST_CASE("preflight report: the table, all rows or the failed ones, tolerates junk") {
  const auto j = preflight_json(two_checks(false));
  const std::string all = format_preflight_table(j);
  CHECK(all.find("battery          uav2     FAIL    12 % < 20 %") != std::string::npos);
  CHECK(all.find("charge or swap the battery\n") != std::string::npos);
  CHECK(all.find("up_axis          -        pass") != std::string::npos);  // the fleet's check
  CHECK(all.find(" \n") == std::string::npos);                             // no trailing padding
  CHECK(all.find("preflight: FAIL (1 of 3 checks failed)") != std::string::npos);
  const std::string failed = format_preflight_table(j, true);
  CHECK(failed.find("battery") != std::string::npos);
  CHECK(failed.find("link ") == std::string::npos);
  CHECK(format_preflight_table(preflight_json(two_checks(true))).find("preflight: pass (0 of 3") !=
        std::string::npos);
  CHECK(format_preflight_table(nlohmann::json::array()) == "preflight: ?\n");
  const std::string junk =
      format_preflight_table(nlohmann::json{{"checks", {1, nlohmann::json{{"name", 3}}}}});
  CHECK(junk.find("?        FAIL") != std::string::npos);
}
