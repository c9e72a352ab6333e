// Tests of core/formation: validation and generators.
#include <catch2/catch.hpp>

#include <cmath>

#include "skein/core/formation.hpp"

using namespace skein::core;

namespace {
Slot at(double lx, double ly, double dz = 0.0) {
  Slot s;
  s.lx = lx;
  s.ly = ly;
  s.dz = dz;
  return s;
}
bool mentions(const std::vector<std::string>& errors, const std::string& what) {
  for (const auto& e : errors) {
    if (e.find(what) != std::string::npos) return true;
  }
  return false;
}
}  // namespace

TEST_CASE("validate_formation accepts a good formation and names each problem", "[formation]") {
  Formation f{"test", {at(-1.0, 0.5), at(-1.0, -0.5)}};
  CHECK(validate_formation(f, 0.5).empty());
  CHECK(validate_formation(f, 1.0).empty());  // the pair is exactly 1.0 apart: still ok
  const auto too_close = validate_formation(f, 1.2);
  CHECK(mentions(too_close, "slots 1 and 2"));
  CHECK(mentions(too_close, "'test'"));

  Formation g{"g", {at(0.2, 0.1), at(-1.0, 0.0)}};
  const auto e = validate_formation(g, 0.5);
  REQUIRE(e.size() == 1);
  CHECK(mentions(e, "slot 1 is"));
  CHECK(mentions(e, "leader"));

  // dz counts: a slot right above the leader but high enough is fine.
  Formation above{"above", {at(0.0, 0.0, 0.8)}};
  CHECK(validate_formation(above, 0.5).empty());

  Formation nan{"nan", {at(std::nan(""), 0.0), at(-1.0, 0.0)}};
  const auto en = validate_formation(nan, 0.5);
  REQUIRE(en.size() == 1);
  CHECK(mentions(en, "non-finite"));

  CHECK(mentions(validate_formation(f, 0.0), "minimum separation"));
  CHECK(mentions(validate_formation(f, -1.0), "minimum separation"));
  CHECK(mentions(validate_formation(f, INFINITY), "minimum separation"));
  CHECK(validate_formation(Formation{"empty", {}}, 0.5).empty());
}

TEST_CASE("generated formations are valid for n = 1..20 at spacing >= min separation",
          "[formation]") {
  const double min_sep = 0.5;
  for (double spacing : {0.5, 0.7, 1.3}) {
    for (int n = 1; n <= 20; ++n) {
      INFO("n " << n << " spacing " << spacing);
      for (const Formation& f :
           {make_v(n, spacing), make_column(n, spacing), make_line_abreast(n, spacing),
            make_triangle(n, spacing), make_circle(n, circle_radius_for(n, spacing))}) {
        INFO(f.name);
        CHECK(f.slots.size() == static_cast<std::size_t>(n));
        const auto errors = validate_formation(f, min_sep * (1 - 1e-9));
        CHECK(errors.empty());
        // And not valid against a separation clearly above the spacing (the shapes are tight).
        CHECK_FALSE(validate_formation(f, spacing * 1.01).empty());
      }
    }
  }
  CHECK(make_v(0, 1.0).slots.empty());
  CHECK(make_column(-3, 1.0).slots.empty());
}

TEST_CASE("shapes: column, V, triangle, line abreast, circle", "[formation]") {
  const Formation col = make_column(3, 0.8);
  CHECK(col.slots[0].lx == Approx(-0.8));
  CHECK(col.slots[1].lx == Approx(-1.6));  // follower 2 behind follower 1 (Fig. 14b)
  CHECK(col.slots[1].ly == 0.0);

  const Formation v2 = make_v(2, 1.0), tri2 = make_triangle(2, 1.0);
  REQUIRE(tri2.slots.size() == 2);
  for (int i = 0; i < 2; ++i) {
    CHECK(v2.slots[i].lx == Approx(tri2.slots[i].lx));
    CHECK(v2.slots[i].ly == Approx(tri2.slots[i].ly));
  }
  // The paper's triangle: both behind, one each side, equilateral with the leader.
  CHECK(tri2.slots[0].lx < 0.0);
  CHECK(tri2.slots[0].ly > 0.0);
  CHECK(tri2.slots[1].ly < 0.0);
  CHECK(std::hypot(tri2.slots[0].lx, tri2.slots[0].ly) == Approx(1.0));
  CHECK(std::hypot(tri2.slots[0].lx - tri2.slots[1].lx, tri2.slots[0].ly - tri2.slots[1].ly) ==
        Approx(1.0));

  const Formation v5 = make_v(5, 1.0);
  CHECK(v5.slots[4].ly > 0.0);  // third rank, left arm
  CHECK(std::hypot(v5.slots[4].lx, v5.slots[4].ly) == Approx(3.0));

  const Formation line = make_line_abreast(3, 0.6);
  CHECK(line.slots[0].ly == Approx(0.6));
  CHECK(line.slots[1].ly == Approx(-0.6));
  CHECK(line.slots[2].ly == Approx(1.2));
  CHECK(line.slots[2].lx == 0.0);

  const Formation circ = make_circle(4, 1.5);
  CHECK(circ.slots[0].lx == Approx(-1.5));  // first straight behind
  for (const Slot& s : circ.slots) CHECK(std::hypot(s.lx, s.ly) == Approx(1.5));
  CHECK(circle_radius_for(1, 0.5) == 0.5);
  CHECK(circle_radius_for(6, 0.5) == Approx(0.5));  // hexagon: chord = radius
  CHECK(circle_radius_for(12, 0.5) > 0.5);
}
