#include "skein/core/formation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace skein::core {
namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

double distance(const Slot& a, const Slot& b) {
  return std::sqrt((a.lx - b.lx) * (a.lx - b.lx) + (a.ly - b.ly) * (a.ly - b.ly) +
                   (a.dz - b.dz) * (a.dz - b.dz));
}

Formation named(const char* name, int n) {
  Formation f;
  f.name = name;
  if (n > 0) f.slots.reserve(static_cast<std::size_t>(n));
  return f;
}

Slot at(double lx, double ly) {
  Slot s;
  s.lx = lx;
  s.ly = ly;
  return s;
}

}  // namespace

std::vector<std::string> validate_formation(const Formation& f, double min_sep) {
  std::vector<std::string> errors;
  const std::string who = "formation '" + f.name + "': ";
  if (!std::isfinite(min_sep) || min_sep <= 0.0) {
    errors.push_back(who + "minimum separation " + num(min_sep) + " must be finite and > 0");
    return errors;
  }
  std::vector<bool> ok(f.slots.size(), true);
  for (std::size_t i = 0; i < f.slots.size(); ++i) {
    const Slot& s = f.slots[i];
    if (!std::isfinite(s.lx) || !std::isfinite(s.ly) || !std::isfinite(s.dz) ||
        !std::isfinite(s.dyaw)) {
      errors.push_back(who + "slot " + std::to_string(i + 1) + " has a non-finite value");
      ok[i] = false;
      continue;
    }
    const double d = distance(s, Slot{});
    if (d < min_sep) {
      errors.push_back(who + "slot " + std::to_string(i + 1) + " is " + num(d) +
                       " m from the leader (minimum " + num(min_sep) + " m)");
    }
  }
  for (std::size_t i = 0; i < f.slots.size(); ++i) {
    for (std::size_t j = i + 1; j < f.slots.size(); ++j) {
      if (!ok[i] || !ok[j]) continue;
      const double d = distance(f.slots[i], f.slots[j]);
      if (d < min_sep) {
        errors.push_back(who + "slots " + std::to_string(i + 1) + " and " + std::to_string(j + 1) +
                         " are " + num(d) + " m apart (minimum " + num(min_sep) + " m)");
      }
    }
  }
  return errors;
}

Formation make_v(int n, double spacing) {
  Formation f = named("v", n);
  const double c = std::cos(M_PI / 6.0), s = std::sin(M_PI / 6.0);
  for (int k = 0; k < n; ++k) {
    const double r = (k / 2 + 1) * spacing;
    f.slots.push_back(at(-r * c, (k % 2 == 0 ? 1.0 : -1.0) * r * s));
  }
  return f;
}

Formation make_column(int n, double spacing) {
  Formation f = named("column", n);
  for (int k = 0; k < n; ++k) f.slots.push_back(at(-(k + 1) * spacing, 0.0));
  return f;
}

Formation make_line_abreast(int n, double spacing) {
  Formation f = named("line_abreast", n);
  for (int k = 0; k < n; ++k) {
    f.slots.push_back(at(0.0, (k % 2 == 0 ? 1.0 : -1.0) * (k / 2 + 1) * spacing));
  }
  return f;
}

double circle_radius_for(int n, double spacing) {
  if (n <= 1) return spacing;
  return std::max(spacing, spacing / (2.0 * std::sin(M_PI / n)));
}

Formation make_circle(int n, double radius) {
  Formation f = named("circle", n);
  for (int k = 0; k < n; ++k) {
    const double a = M_PI + 2.0 * M_PI * k / n;
    f.slots.push_back(at(radius * std::cos(a), radius * std::sin(a)));
  }
  return f;
}

Formation make_triangle(int n, double spacing) {
  Formation f = named("triangle", n);
  const double row_dx = spacing * std::sqrt(3.0) / 2.0;
  for (int row = 1; static_cast<int>(f.slots.size()) < n; ++row) {
    // Row `row` has row + 1 places at y = (row/2 - j) * spacing; fill from the middle out,
    // left (+y) first on ties.
    std::vector<double> ys;
    for (int j = 0; j <= row; ++j) ys.push_back((row / 2.0 - j) * spacing);
    std::stable_sort(ys.begin(), ys.end(), [](double a, double b) {
      if (std::abs(a) != std::abs(b)) return std::abs(a) < std::abs(b);
      return a > b;
    });
    for (double y : ys) {
      if (static_cast<int>(f.slots.size()) == n) break;
      f.slots.push_back(at(-row * row_dx, y));
    }
  }
  return f;
}

}  // namespace skein::core
