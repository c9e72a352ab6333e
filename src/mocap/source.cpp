#include "skein/mocap/source.hpp"

#include "skein/mocap/natnet_client.hpp"
#include "skein/mocap/vrpn_client.hpp"

namespace skein::mocap {

std::vector<BodyBinding> bindings_for(const std::vector<config::DroneConfig>& drones,
                                      config::MocapProtocol protocol) {
  std::vector<BodyBinding> out;
  out.reserve(drones.size());
  for (std::size_t i = 0; i < drones.size(); ++i) {
    const config::DroneConfig& d = drones[i];
    BodyBinding b{d.body_name, d.body_id, i};
    // VRPN addresses trackers by name only: an id-only drone is its drone name.
    if (protocol == config::MocapProtocol::vrpn && b.name.empty()) b.name = d.name;
    out.push_back(std::move(b));
  }
  return out;
}

std::unique_ptr<Source> make_source(const config::MocapConfig& cfg,
                                    std::vector<BodyBinding> bindings, PoseBuffer& buffer) {
  switch (cfg.protocol) {
    case config::MocapProtocol::natnet:
      return make_natnet_source(cfg, std::move(bindings), buffer);
    case config::MocapProtocol::vrpn:
      return make_vrpn_source(cfg, std::move(bindings), buffer);
  }
  return nullptr;
}

}  // namespace skein::mocap
