# One follower drone of a follower daemon (the ROS twin of skein_msgs::msg::dds_::FollowerDrone_).
string name
float64 lx                        # measured, leader frame, m
float64 ly
float64 dz
Slot slot                         # commanded
bool active                       # airborne, tracked, not retired
bool airborne                     # in the air, retired or not
