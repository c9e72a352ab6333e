# A follower daemon's state for the leader's daemon (the ROS twin of
# skein_msgs::msg::dds_::FollowerState_; field order is the wire order).
std_msgs/Header header            # stamp: the loop tick it describes
string source                     # the follower daemon's dds.daemon_id
uint32 seq
FollowerDrone[] drones
uint32 switch_ack                 # the switch it holds ready (0: none)
int64 age_at_send_ns              # send time - the tick's time, on the sender's clock
bool formup_wait                  # it holds its drones for the leader daemon's joint form-up
float64 formup_left_s             # its own form-up flies this long still (s; 0: none)
bool formup_held                  # its drones hold where they are, its form-up not flown: no switch
