# One drone in Skein's fleet status (the ROS twin of skein_msgs::msg::dds_::DroneStatus_ in
# idl/skein_ros.idl; field order is the wire order).
string name
bool leader
string mode              # off takeoff track form hover hold keep_clear land emergency
string reason            # why it is in its mode (core::Reason)
string link              # the Tello link state
bool retired
bool pose_ok
int8 battery             # percent, -1 unknown
float64 mocap_age        # s, -1 never seen
float64 formation_error  # m (eq. 5), 0 for the leader
