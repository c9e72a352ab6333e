# A slot in the leader's frame (the ROS twin of skein_msgs::msg::dds_::Slot_).
float64 lx                        # m, forward
float64 ly                        # m, left
float64 dz                        # m, up
float64 dyaw                      # rad
