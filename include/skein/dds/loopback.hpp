// The Cyclone DDS configuration that keeps a flight on loopback: interface lo, no multicast,
// unicast discovery of 127.0.0.1 (multicast discovery on loopback is unreliable here; see
// shared/reference/lab-dds-deploy.md). The DDS integration flights and skein-bench's remote
// section pass it as CYCLONEDDS_URI, so nothing they start talks on any other interface.
#pragma once

namespace skein::dds {

inline constexpr const char* kLoopbackCycloneUri =
    "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/>"
    "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
    "<ParticipantIndex>auto</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>"
    "</Discovery></Domain></CycloneDDS>";

}  // namespace skein::dds
