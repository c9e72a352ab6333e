// core/enum_names.hpp and the name tables of core (core/names.hpp): every value round-trips,
// unknown names are refused, and each table has one entry per enumerator (static_asserts next to
// the tables; repeated here so a test names a broken one).
#include <catch2/catch.hpp>

#include <string>

#include "skein/core/enum_names.hpp"
#include "skein/core/names.hpp"

using namespace skein::core;

namespace {

template <typename E, std::size_t N>
void round_trips(const EnumNames<E, N>& table) {
  for (const auto& [value, name] : table) {
    INFO(std::string(name));
    CHECK(name_of(table, value) == name);
    REQUIRE(parse(table, name).has_value());
    CHECK(*parse(table, name) == value);
  }
  CHECK_FALSE(parse(table, "no such name").has_value());
  CHECK_FALSE(parse(table, "").has_value());
  CHECK(names_unique(table));
}

enum class Three : unsigned char { a, b, c };
constexpr EnumNames<Three, 3> kThree{{{Three::a, "a"}, {Three::b, "b"}, {Three::c, "c"}}};
static_assert(name_of(kThree, Three::b) == "b");
static_assert(parse(kThree, "c") == Three::c);
static_assert(!parse(kThree, "d").has_value());
static_assert(covers(kThree, Three::c));
constexpr EnumNames<Three, 2> kMissing{{{Three::a, "a"}, {Three::c, "c"}}};
static_assert(!covers(kMissing, Three::c));
constexpr EnumNames<Three, 3> kOutOfOrder{{{Three::b, "b"}, {Three::a, "a"}, {Three::c, "c"}}};
static_assert(!covers(kOutOfOrder, Three::c));
constexpr EnumNames<Three, 3> kTwice{{{Three::a, "a"}, {Three::b, "a"}, {Three::c, "c"}}};
static_assert(!names_unique(kTwice));

}  // namespace

TEST_CASE("enum names: name_of, parse, covers on a small table") {
  CHECK(name_of(kMissing, Three::b) == "?");
  CHECK(name_of(kMissing, Three::b, "none") == "none");
  CHECK(parse(kThree, "A") == std::nullopt);  // exact, case-sensitive
  round_trips(kThree);
}

TEST_CASE("enum names: core's tables round-trip and cover every enumerator") {
  round_trips(kFleetStateNames);
  round_trips(kDroneModeNames);
  round_trips(kReasonNames);
  round_trips(kActionNames);
  round_trips(kLinkStateNames);
  round_trips(kFlightStatusNames);
  round_trips(kBindStateNames);
  CHECK(covers(kFleetStateNames, FleetState::emergency));
  CHECK(covers(kDroneModeNames, DroneMode::emergency));
  CHECK(covers(kReasonNames, Reason::telemetry_mismatch));
  CHECK(covers(kActionNames, Action::stop));
  CHECK(covers(kLinkStateNames, LinkState::lost));
  CHECK(covers(kFlightStatusNames, FlightStatus::landing));
  CHECK(covers(kBindStateNames, BindState::shared_id));
}

TEST_CASE("enum names: to_string prints the tables' names, byte for byte") {
  CHECK(std::string(to_string(FleetState::taking_off)) == "taking_off");
  CHECK(std::string(to_string(DroneMode::keep_clear)) == "keep_clear");
  CHECK(std::string(to_string(Reason::operator_land)) == "operator_land");
  CHECK(std::string(to_string(Action::land)) == "land");
  CHECK(std::string(to_string(LinkState::connecting)) == "connecting");
  CHECK(std::string(to_string(FlightStatus::landing)) == "landing");
  CHECK(std::string(to_string(BindState::waiting)) == "waiting for definitions");
  CHECK(std::string(to_string(BindState::shared_id)) == "streaming id shared");
  CHECK(std::string(to_string(static_cast<FleetState>(200))) == "?");
  for (const auto& [value, name] : kReasonNames) CHECK(to_string(value) == name);
  for (const auto& [value, name] : kBindStateNames) CHECK(to_string(value) == name);
}
