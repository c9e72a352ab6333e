// Topic and type names, and the Cyclone configuration skeind builds.
#include <catch2/catch.hpp>

#include "skein/dds/names.hpp"

using namespace skein::dds;

TEST_CASE("dds names: a ROS topic is the DDS topic under rt/") {
  CHECK(dds_topic("/skein/uav1/pose") == "rt/skein/uav1/pose");
  CHECK(dds_topic("/tf") == "rt/tf");
  CHECK(drone_topic("/skein", "uav1", "pose") == "/skein/uav1/pose");
  CHECK(dds_topic(drone_topic("/lab/a", "uav2", "setpoint")) == "rt/lab/a/uav2/setpoint");
  CHECK(fleet_topic("/skein", "leader/reference") == "/skein/leader/reference");
}

TEST_CASE("dds names: a ROS type is pkg::msg::dds_::Name_") {
  CHECK(dds_type("geometry_msgs/msg/PoseStamped") == "geometry_msgs::msg::dds_::PoseStamped_");
  CHECK(dds_type("tf2_msgs/msg/TFMessage") == "tf2_msgs::msg::dds_::TFMessage_");
  CHECK(dds_type("skein_msgs/msg/FleetStatus") == "skein_msgs::msg::dds_::FleetStatus_");
}

namespace {
constexpr const char* kOneReceiveThread =
    "<Internal><MultipleReceiveThreads>false</MultipleReceiveThreads></Internal>";
}

TEST_CASE("dds config: without peers or interface only one receive thread, CYCLONEDDS_URI first") {
  DdsOptions o;
  CHECK(cyclone_config(o, nullptr) == std::string("<CycloneDDS><Domain id=\"any\">") +
                                          kOneReceiveThread + "</Domain></CycloneDDS>");
  const std::string e = cyclone_config(o, "<CycloneDDS/>");
  CHECK(e.rfind("<CycloneDDS/>,<CycloneDDS>", 0) == 0);
  CHECK(e.find("General") == std::string::npos);
  CHECK(e.find(kOneReceiveThread) != std::string::npos);
  o.peers = {"127.0.0.1", "10.0.0.7"};
  const std::string c = cyclone_config(o, "file:///etc/lab.xml");
  CHECK(c.rfind("file:///etc/lab.xml,<CycloneDDS>", 0) == 0);
  CHECK(c.find("<Peer address=\"127.0.0.1\"/><Peer address=\"10.0.0.7\"/>") != std::string::npos);
  CHECK(c.find("<AllowMulticast>false</AllowMulticast>") != std::string::npos);
  CHECK(c.find("<ParticipantIndex>auto</ParticipantIndex>") != std::string::npos);
  CHECK(c.find("NetworkInterface") == std::string::npos);
  CHECK(c.find(kOneReceiveThread) != std::string::npos);
}

TEST_CASE("dds config: the interface applies only without CYCLONEDDS_URI") {
  DdsOptions o;
  o.interface = "lo";
  const std::string c = cyclone_config(o, "");
  CHECK(c.find("<NetworkInterface name=\"lo\"/>") != std::string::npos);
  CHECK(c.find("AllowMulticast") == std::string::npos);  // no peers: multicast as configured
  CHECK(c.find(kOneReceiveThread) != std::string::npos);
  // The lab's file chooses the interfaces.
  CHECK(cyclone_config(o, "<CycloneDDS/>").find("NetworkInterface") == std::string::npos);
}

TEST_CASE("dds qos: the follower state reader holds several states of every follower daemon") {
  // Keyless FollowerState_: one instance for all follower daemons; depth 1 lost all but one.
  STATIC_REQUIRE(kFollowerStateDepth >= 2 * skein::core::kMaxFollowerDaemons);
}

TEST_CASE("dds names: Cyclone's own thread names and nothing of the daemon's") {
  for (const char* n : {"gc", "lease", "fsm", "tev", "recv", "recvUC", "recvMC", "recvMC0",
                        "tev.user", "dq.builtins", "dq.user", "xmit.user"})
    CHECK(skein::dds::cyclone_thread_name(n));
  for (const char* n : {"", "skeind", "skein-bench", "skein-dds", "skein-loop", "skein-io", "g",
                        "gcx", "leases", "tevx", "dq", "xmit", "bench-sniffer", "rec"})
    CHECK_FALSE(skein::dds::cyclone_thread_name(n));
}
