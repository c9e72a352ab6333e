# One remote drone's path in a formation switch across daemons (the ROS twin of
# skein_msgs::msg::dds_::SwitchPath_; a minimum-jerk path, core/transition.hpp).
string drone
Slot start
Slot target
float64 delay                     # s before it moves
float64 duration                  # s of motion
float64 bump                      # m of temporary extra dz
float64 bump_ramp                 # fraction of the path spent rising (and descending)
