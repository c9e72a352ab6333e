// The name tables of core's enums (enum_names.hpp): the one place each name is written. The
// to_string functions of supervisor.hpp, drone_link.hpp and body_binding.hpp read them; so can
// any parser. Every name here is pinned by the status JSON, the flight-log CSV and messages:
// change none. Control-loop safe (constexpr data).
#pragma once

#include "skein/core/body_binding.hpp"
#include "skein/core/drone_link.hpp"
#include "skein/core/enum_names.hpp"
#include "skein/core/supervisor.hpp"

namespace skein::core {

inline constexpr EnumNames<FleetState, 9> kFleetStateNames{{
    {FleetState::idle, "idle"},
    {FleetState::taking_off, "taking_off"},
    {FleetState::forming, "forming"},
    {FleetState::flying, "flying"},
    {FleetState::switching, "switching"},
    {FleetState::holding, "holding"},
    {FleetState::landing, "landing"},
    {FleetState::landed, "landed"},
    {FleetState::emergency, "emergency"},
}};
static_assert(covers(kFleetStateNames, FleetState::emergency) && names_unique(kFleetStateNames));

inline constexpr EnumNames<DroneMode, 9> kDroneModeNames{{
    {DroneMode::off, "off"},
    {DroneMode::takeoff, "takeoff"},
    {DroneMode::track, "track"},
    {DroneMode::form, "form"},
    {DroneMode::hover, "hover"},
    {DroneMode::hold, "hold"},
    {DroneMode::keep_clear, "keep_clear"},
    {DroneMode::land, "land"},
    {DroneMode::emergency, "emergency"},
}};
static_assert(covers(kDroneModeNames, DroneMode::emergency) && names_unique(kDroneModeNames));

inline constexpr EnumNames<Reason, 14> kReasonNames{{
    {Reason::none, "none"},
    {Reason::fleet, "fleet"},
    {Reason::operator_land, "operator_land"},
    {Reason::battery, "battery"},
    {Reason::geofence, "geofence"},
    {Reason::mocap_lost, "mocap_lost"},
    {Reason::link_lost, "link_lost"},
    {Reason::link_back, "link_back"},
    {Reason::leader_lost, "leader_lost"},
    {Reason::separation, "separation"},
    {Reason::stray, "stray"},
    {Reason::takeoff_failed, "takeoff_failed"},
    {Reason::identity, "identity"},
    {Reason::telemetry_mismatch, "telemetry_mismatch"},
}};
static_assert(covers(kReasonNames, Reason::telemetry_mismatch) && names_unique(kReasonNames));

// `stop` is the link's (tello::Link); the supervisor never emits it.
inline constexpr EnumNames<Action, 5> kActionNames{{
    {Action::none, "none"},
    {Action::takeoff, "takeoff"},
    {Action::land, "land"},
    {Action::emergency, "emergency"},
    {Action::stop, "stop"},
}};
static_assert(covers(kActionNames, Action::stop) && names_unique(kActionNames));

inline constexpr EnumNames<LinkState, 3> kLinkStateNames{{
    {LinkState::connecting, "connecting"},
    {LinkState::ok, "ok"},
    {LinkState::lost, "lost"},
}};
static_assert(covers(kLinkStateNames, LinkState::lost) && names_unique(kLinkStateNames));

inline constexpr EnumNames<FlightStatus, 4> kFlightStatusNames{{
    {FlightStatus::landed, "landed"},
    {FlightStatus::taking_off, "taking_off"},
    {FlightStatus::flying, "flying"},
    {FlightStatus::landing, "landing"},
}};
static_assert(covers(kFlightStatusNames, FlightStatus::landing) &&
              names_unique(kFlightStatusNames));

inline constexpr EnumNames<BindState, 7> kBindStateNames{{
    {BindState::waiting, "waiting for definitions"},
    {BindState::bound_by_name, "bound by name"},
    {BindState::bound_by_id, "bound by id"},
    {BindState::name_missing, "name not in definitions"},
    {BindState::id_missing, "id not in definitions"},
    {BindState::disagree, "id and name disagree"},
    {BindState::shared_id, "streaming id shared"},
}};
static_assert(covers(kBindStateNames, BindState::shared_id) && names_unique(kBindStateNames));

}  // namespace skein::core
