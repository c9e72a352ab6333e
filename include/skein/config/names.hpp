// The name tables of the config's enums (core/enum_names.hpp): the names the config files use,
// in the order the "must be one of" messages list them. The readers parse with them; anything
// printing these enums (daemon.cpp's and sim/lab.cpp's protocol name, sim_config's up_axis)
// can use name_of on the same table. Control-loop safe (constexpr data).
#pragma once

#include "skein/config/config.hpp"
#include "skein/core/enum_names.hpp"
#include "skein/core/geometry.hpp"
#include "skein/core/trajectory.hpp"

namespace skein::config {

inline constexpr core::EnumNames<MocapProtocol, 2> kMocapProtocolNames{{
    {MocapProtocol::natnet, "natnet"},
    {MocapProtocol::vrpn, "vrpn"},
}};
static_assert(core::covers(kMocapProtocolNames, MocapProtocol::vrpn));

inline constexpr core::EnumNames<core::UpAxis, 2> kUpAxisNames{{
    {core::UpAxis::Z, "z"},
    {core::UpAxis::Y, "y"},
}};
static_assert(core::covers(kUpAxisNames, core::UpAxis::Y));

/// The shapes `generate:` makes (FormationShape::listed is the absence of one: no name).
inline constexpr core::EnumNames<FormationShape, 5> kGeneratedShapeNames{{
    {FormationShape::v, "v"},
    {FormationShape::column, "column"},
    {FormationShape::line, "line"},
    {FormationShape::circle, "circle"},
    {FormationShape::triangle, "triangle"},
}};
static_assert(core::names_unique(kGeneratedShapeNames));

inline constexpr core::EnumNames<core::TrajectoryKind, 4> kTrajectoryKindNames{{
    {core::TrajectoryKind::hover, "hover"},
    {core::TrajectoryKind::waypoints, "waypoints"},
    {core::TrajectoryKind::circle, "circle"},
    {core::TrajectoryKind::figure8, "figure8"},
}};
static_assert(core::covers(kTrajectoryKindNames, core::TrajectoryKind::figure8));

inline constexpr core::EnumNames<TuningMode, 2> kTuningModeNames{{
    {TuningMode::manual, "manual"},
    {TuningMode::auto_, "auto"},
}};
static_assert(core::covers(kTuningModeNames, TuningMode::auto_));

}  // namespace skein::config
