# Skein's fleet status (the ROS twin of skein_msgs::msg::dds_::FleetStatus_ in idl/skein_ros.idl;
# field order is the wire order).
std_msgs/Header header
string source            # the sending daemon's dds.daemon_id (several daemons share <ns>/status)
string state             # idle taking_off forming flying switching holding landing landed emergency
string formation
string trajectory        # a config trajectory's name, or "external"
float64 trajectory_time
uint64 tick
DroneStatus[] drones
