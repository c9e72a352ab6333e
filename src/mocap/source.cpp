#include "skein/mocap/source.hpp"

#include "skein/mocap/natnet_client.hpp"
#include "skein/mocap/vrpn_client.hpp"

namespace skein::mocap {

std::unique_ptr<Source> make_source(const SourceOptions& cfg, std::vector<BodyBinding> bindings,
                                    PoseBuffer& buffer) {
  switch (cfg.protocol) {
    case Protocol::natnet:
      return make_natnet_source(cfg, std::move(bindings), buffer);
    case Protocol::vrpn:
      return make_vrpn_source(cfg, std::move(bindings), buffer);
  }
  return nullptr;
}

}  // namespace skein::mocap
