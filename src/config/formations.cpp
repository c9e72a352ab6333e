// `formations:`, `trajectories:` and the defaults that name them. Not control-loop safe.
//
// formations: a map name -> either
//   slots:    {drone: [lx, ly], drone: [lx, ly, dz, dyaw_deg], drone: {lx:, ly:, dz:, dyaw_deg:}}
//   generate: {shape: v|column|line|triangle, spacing: m}  or  {shape: circle, radius: m}
// trajectories: a map name -> {kind: hover|waypoints|circle|figure8, ...}
#include <algorithm>
#include <cmath>
#include <string>

#include "sections.hpp"
#include "skein/config/names.hpp"
#include "skein/core/formation.hpp"

namespace skein::config::detail {

namespace {

std::string key_text(const YAML::Node& k) {
  return k.IsScalar() ? k.Scalar() : std::string();
}

// A slot's ranges: metres and degrees (as written in the file).
const Range kSlotDegrees = Range::closed(-180, 180);
const Range kSlotLength = Range::closed(-100, 100);

}  // namespace

const Fields<core::Slot>& slot_fields() {
  using S = core::Slot;
  static const Fields<S> fields = {
      number("lx", &S::lx, kSlotLength, true),
      number("ly", &S::ly, kSlotLength, true),
      number("dz", &S::dz, kSlotLength),
      degrees("dyaw_deg", &S::dyaw, kSlotDegrees),
  };
  return fields;
}

namespace {

// A slot: [lx, ly(, dz(, dyaw_deg))] or {lx, ly, dz, dyaw_deg}. Metres, degrees in the file.
bool read_slot(Reader& r, const YAML::Node& v, const std::string& p, core::Slot& s) {
  const Range deg = kSlotDegrees;
  const Range len = kSlotLength;
  if (v.IsSequence()) {
    if (v.size() < 2 || v.size() > 4) {
      r.error(v, p,
              "a slot is [lx, ly], [lx, ly, dz] or [lx, ly, dz, dyaw_deg]; got " +
                  std::to_string(v.size()) + " numbers");
      return false;
    }
    bool ok = r.as_double(v[0], index_path(p, 0), s.lx, len);
    ok = r.as_double(v[1], index_path(p, 1), s.ly, len) && ok;
    if (v.size() > 2) ok = r.as_double(v[2], index_path(p, 2), s.dz, len) && ok;
    double d = 0.0;
    if (v.size() > 3 && r.as_double(v[3], index_path(p, 3), d, deg))
      s.dyaw = d * M_PI / 180.0;
    else if (v.size() > 3)
      ok = false;
    return ok;
  }
  if (v.IsMap()) {
    const Fields<core::Slot>& fields = slot_fields();
    if (!check_fields(r, v, p, fields)) return false;
    const std::size_t before = r.errors().size();
    read_checked_fields(r, v, p, fields, s);
    return r.errors().size() == before;
  }
  r.error(v, p, "a slot is [lx, ly(, dz(, dyaw_deg))] or a map; got " + describe_node(v));
  return false;
}

// Eq. 3's l^d must keep every slot min_separation_m from the others and from the leader (at
// the leader-frame origin): core::validate_formation is the rule. Each problem is reported at the
// slot that introduces it (validating the first i + 1 slots for slot i).
void check_separation(Reader& r, const FormationSpec& f, const std::vector<YAML::Node>& at,
                      const std::string& p, double min_sep) {
  core::Formation prefix;
  prefix.name = f.name;
  std::vector<std::string> before;
  for (std::size_t i = 0; i < f.slots.size(); ++i) {
    prefix.slots.push_back(f.slots[i]);
    std::vector<std::string> now = core::validate_formation(prefix, min_sep);
    for (const std::string& problem : now)
      if (std::find(before.begin(), before.end(), problem) == before.end())
        r.error(at[i], join_path(p, f.drones[i]),
                problem +
                    ": closer than safety.min_separation_m (slots are numbered in the "
                    "order listed; this is slot " +
                    std::to_string(i + 1) + ")");
    before = std::move(now);
  }
}

void read_listed(Reader& r, const YAML::Node& n, const std::string& p, const Config& c,
                 FormationSpec& f) {
  if (!n.IsMap() || n.size() == 0) {
    r.error(n, p, "expected a map drone: [lx, ly(, dz(, dyaw_deg))], got " + describe_node(n));
    return;
  }
  std::vector<YAML::Node> at;
  for (const auto& kv : n) {
    const std::string name = key_text(kv.first);
    const std::string sp = join_path(p, name);
    if (name.empty()) {
      r.error(kv.first, p, "keys are drone names, got " + describe_node(kv.first));
      continue;
    }
    bool bad_name = false;
    if (c.drone_index(name) < 0 && c.dds.follower_daemons.empty()) {
      r.error(kv.first, sp,
              "unknown drone '" + name +
                  "' (not in drones; a follower daemon's drone needs dds.follower_daemons)");
      bad_name = true;
    } else if (name == c.leader) {
      r.error(kv.first, sp, "the leader '" + name + "' cannot take a follower slot");
      bad_name = true;
    }
    for (const auto& d : f.drones)
      if (d == name) {
        r.error(kv.first, sp, "drone '" + name + "' has two slots in this formation");
        bad_name = true;
      }
    core::Slot s;
    if (!read_slot(r, kv.second, sp, s) || bad_name) continue;
    f.drones.push_back(name);
    f.slots.push_back(s);
    at.push_back(kv.first);
  }
  if (!c.leader.empty())
    for (const auto& d : c.drones) {
      if (d.name.empty() || d.name == c.leader) continue;
      bool found = false;
      for (const auto& kv : n) found = found || key_text(kv.first) == d.name;
      if (!found)
        r.error(n, p,
                "no slot for follower '" + d.name + "': a formation must cover every follower");
    }
  // The slots that did parse are checked even when others did not.
  check_separation(r, f, at, p, c.safety.min_separation_m);
}

void read_generated(Reader& r, const YAML::Node& n, const std::string& p, const Config& c,
                    FormationSpec& f) {
  if (!r.check_map(n, p, {"shape", "spacing", "radius"}, true)) return;
  FormationShape shape = FormationShape::listed;
  if (!r.get_enum(n, p, "shape", shape, kGeneratedShapeNames, true)) return;
  f.shape = shape;
  const double min_sep = c.safety.min_separation_m;
  const bool circle = shape == FormationShape::circle;
  const char* key = circle ? "radius" : "spacing";
  const char* other = circle ? "spacing" : "radius";
  if (Reader::has(n, other))
    r.error(Reader::child(n, other), join_path(p, other),
            std::string("shape ") + (circle ? "circle takes 'radius'" : "takes 'spacing'") +
                ", not '" + other + "'");
  if (!r.get_double(n, p, key, f.spacing, Range::open_closed(0, 100), true)) return;
  // Generate for the followers there are and check with the same rule as listed slots.
  const int followers = c.drones.empty() ? 0 : static_cast<int>(c.drones.size()) - 1;
  core::Formation g = generate_formation(f, followers);
  for (const std::string& problem : core::validate_formation(g, min_sep))
    r.error(Reader::child(n, key), join_path(p, key),
            problem + " with " + std::to_string(followers) + " followers: " + key + " " +
                format_number(f.spacing) + " m is too small for safety.min_separation_m");
}

}  // namespace

void read_formations(Reader& r, const YAML::Node& root, Config& c) {
  const YAML::Node n = Reader::child(root, "formations");
  const std::string p = "formations";
  const bool followers = c.drones.size() > 1;
  if (!n.IsDefined() || n.IsNull()) {
    if (followers)
      r.error(n.IsDefined() ? n : root, p,
              "at least one formation is required when there are followers");
  } else if (!n.IsMap()) {
    r.error(n, p,
            "expected a map of formation name -> {slots: ...} or {generate: ...}, got " +
                describe_node(n));
  } else if (n.size() > kMaxFormations) {
    r.error(n, p,
            "too many formations: " + std::to_string(n.size()) + " (at most " +
                std::to_string(kMaxFormations) + ")");
  } else {
    for (const auto& kv : n) {
      FormationSpec f;
      f.name = key_text(kv.first);
      const std::string fp = join_path(p, f.name);
      if (!is_plain_name(f.name)) {
        r.error(kv.first, fp,
                "formation names are 1..64 letters, digits, '_' or '-'; got " +
                    describe_node(kv.first));
        continue;
      }
      bool dup = false;
      for (const auto& o : c.formations) dup = dup || o.name == f.name;
      if (dup) {
        r.error(kv.first, fp, "duplicate formation name '" + f.name + "'");
        continue;
      }
      const YAML::Node v = kv.second;
      if (!r.check_map(v, fp, {"slots", "generate"}, true)) continue;
      const bool has_slots = Reader::has(v, "slots"), has_gen = Reader::has(v, "generate");
      if (has_slots == has_gen) {
        r.error(v, fp, "a formation has exactly one of 'slots' or 'generate'");
        continue;
      }
      if (has_slots)
        read_listed(r, Reader::child(v, "slots"), join_path(fp, "slots"), c, f);
      else
        read_generated(r, Reader::child(v, "generate"), join_path(fp, "generate"), c, f);
      c.formations.push_back(std::move(f));
    }
  }

  if (Reader::has(root, "default_formation")) {
    if (r.get_string(root, "", "default_formation", c.default_formation)) {
      bool found = false;
      for (const auto& f : c.formations) found = found || f.name == c.default_formation;
      if (!found)
        r.error(Reader::child(root, "default_formation"), "default_formation",
                "default_formation must name one of the formations (got '" + c.default_formation +
                    "')");
    }
  } else if (!c.formations.empty()) {
    c.default_formation = c.formations.front().name;
  }
}

namespace {

// Every point the trajectory reaches stays inside the geofence; its speed within the limit.
void check_in_fence(Reader& r, const YAML::Node& at, const std::string& p,
                    const core::TrajectorySpec& t, const SafetyConfig& s) {
  core::Vec3 lo = t.center, hi = t.center;
  if (t.kind == core::TrajectoryKind::circle || t.kind == core::TrajectoryKind::figure8) {
    lo.head<2>().array() -= t.radius;
    hi.head<2>().array() += t.radius;
  } else if (t.kind == core::TrajectoryKind::waypoints && !t.waypoints.empty()) {
    lo = hi = t.waypoints.front();
    for (const auto& w : t.waypoints) {
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
    }
  }
  static const char* axes[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    if (lo[i] < s.geofence_min[i])
      r.error(at, p,
              std::string("leaves the geofence: ") + axes[i] + " reaches " + format_number(lo[i]) +
                  " < safety.geofence_min." + axes[i] + " (" + format_number(s.geofence_min[i]) +
                  ")");
    if (hi[i] > s.geofence_max[i])
      r.error(at, p,
              std::string("leaves the geofence: ") + axes[i] + " reaches " + format_number(hi[i]) +
                  " > safety.geofence_max." + axes[i] + " (" + format_number(s.geofence_max[i]) +
                  ")");
  }
}

void read_trajectory(Reader& r, const YAML::Node& v, const std::string& p, const Config& c,
                     core::TrajectorySpec& t) {
  if (!r.check_map(
          v, p,
          {"kind", "center", "radius", "speed", "waypoints", "yaw_along_path", "yaw_deg", "ramp_s"},
          true))
    return;
  if (!r.get_enum(v, p, "kind", t.kind, kTrajectoryKindNames, true)) return;
  const std::size_t before = r.errors().size();
  const bool round =
      t.kind == core::TrajectoryKind::circle || t.kind == core::TrajectoryKind::figure8;
  const bool wp = t.kind == core::TrajectoryKind::waypoints;
  auto not_used = [&](std::string_view key) {
    if (Reader::has(v, key))
      r.error(
          Reader::child(v, key), join_path(p, key),
          "'" + std::string(key) + "' is not used by kind " + Reader::child(v, "kind").Scalar());
  };
  t.center.z() = c.control.takeoff_altitude_m;
  if (wp)
    not_used("center");
  else
    r.get_vec3(v, p, "center", t.center, Range::closed(-1000, 1000));
  if (round)
    r.get_double(v, p, "radius", t.radius, Range::open_closed(0, 100));
  else
    not_used("radius");
  if (r.get_double(v, p, "speed", t.speed, Range::open_closed(0, 50)) &&
      t.speed > c.safety.max_speed_mps)
    r.error(Reader::child(v, "speed"), join_path(p, "speed"),
            "speed " + format_number(t.speed) + " m/s exceeds safety.max_speed_mps (" +
                format_number(c.safety.max_speed_mps) + ")");
  if (wp) {
    const YAML::Node w = Reader::child(v, "waypoints");
    const std::string wpp = join_path(p, "waypoints");
    if (!w.IsDefined()) {
      r.error(v, wpp, "required key 'waypoints' is missing (kind waypoints)");
    } else if (r.check_sequence(w, wpp, kMaxWaypoints, true)) {
      if (w.size() == 0) r.error(w, wpp, "needs at least one waypoint");
      for (std::size_t i = 0; i < w.size(); ++i) {
        core::Vec3 pt;
        if (r.as_vec3(w[i], index_path(wpp, i), pt, Range::closed(-1000, 1000)))
          t.waypoints.push_back(pt);
      }
    }
  } else {
    not_used("waypoints");
  }
  r.get_bool(v, p, "yaw_along_path", t.yaw_along_path);
  r.get_degrees(v, p, "yaw_deg", t.yaw, Range::closed(-180, 180));
  r.get_double(v, p, "ramp_s", t.ramp_s, Range::closed(0, 60));
  if (r.errors().size() == before) check_in_fence(r, v, p, t, c.safety);
}

}  // namespace

void read_trajectories(Reader& r, const YAML::Node& root, Config& c) {
  const YAML::Node n = Reader::child(root, "trajectories");
  const std::string p = "trajectories";
  if (!n.IsDefined() || n.IsNull()) {
    core::TrajectorySpec hover;  // default: hover at the takeoff altitude over the origin
    hover.name = "hover";
    hover.center.z() = c.control.takeoff_altitude_m;
    c.trajectories.push_back(hover);
  } else if (!n.IsMap()) {
    r.error(n, p, "expected a map of trajectory name -> {kind: ...}, got " + describe_node(n));
  } else if (n.size() > kMaxTrajectories) {
    r.error(n, p,
            "too many trajectories: " + std::to_string(n.size()) + " (at most " +
                std::to_string(kMaxTrajectories) + ")");
  } else {
    for (const auto& kv : n) {
      core::TrajectorySpec t;
      t.name = key_text(kv.first);
      const std::string tp = join_path(p, t.name);
      if (!is_plain_name(t.name)) {
        r.error(kv.first, tp,
                "trajectory names are 1..64 letters, digits, '_' or '-'; got " +
                    describe_node(kv.first));
        continue;
      }
      bool dup = false;
      for (const auto& o : c.trajectories) dup = dup || o.name == t.name;
      if (dup) {
        r.error(kv.first, tp, "duplicate trajectory name '" + t.name + "'");
        continue;
      }
      read_trajectory(r, kv.second, tp, c, t);
      c.trajectories.push_back(std::move(t));
    }
  }

  if (Reader::has(root, "default_trajectory")) {
    if (r.get_string(root, "", "default_trajectory", c.default_trajectory)) {
      bool found = false;
      for (const auto& t : c.trajectories) found = found || t.name == c.default_trajectory;
      if (!found)
        r.error(Reader::child(root, "default_trajectory"), "default_trajectory",
                "default_trajectory must name one of the trajectories (got '" +
                    c.default_trajectory + "')");
    }
  } else if (!c.trajectories.empty()) {
    c.default_trajectory = c.trajectories.front().name;
  }
}

}  // namespace skein::config::detail

namespace skein::config {

core::Formation generate_formation(const FormationSpec& f, int followers) {
  core::Formation g;
  g.name = f.name;
  switch (f.shape) {
    case FormationShape::v:
      g = core::make_v(followers, f.spacing);
      break;
    case FormationShape::column:
      g = core::make_column(followers, f.spacing);
      break;
    case FormationShape::line:
      g = core::make_line_abreast(followers, f.spacing);
      break;
    case FormationShape::circle:  // `radius:` is kept in `spacing`
      g = core::make_circle(followers, f.spacing);
      break;
    case FormationShape::triangle:
      g = core::make_triangle(followers, f.spacing);
      break;
    case FormationShape::listed:
      g.slots = f.slots;
      break;
  }
  g.name = f.name;
  return g;
}

}  // namespace skein::config
