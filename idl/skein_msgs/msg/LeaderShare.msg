# The leader's state, shared by the daemon that flies it with follower daemons (the ROS twin of
# skein_msgs::msg::dds_::LeaderShare_ in idl/skein_ros.idl; field order is the wire order).
std_msgs/Header header            # stamp: the pose's capture time
string source                     # the sending daemon's dds.daemon_id
uint32 seq                        # +1 per sample
string leader                     # the leader drone's name
geometry_msgs/Point position      # world (Z up), m
float64 yaw                       # rad
geometry_msgs/Vector3 velocity    # m/s
geometry_msgs/Vector3 acceleration  # m/s^2: its trajectory's (0 off-track)
float64 trajectory_time
string formation
string state                      # idle taking_off forming flying switching holding landing landed emergency
string flight                     # the leader's: landed taking_off flying landing
bool leader_tracked
int64 age_at_send_ns              # send time - capture time, on the sender's clock
int64 capture_monotonic_ns        # capture time on the sender's CLOCK_MONOTONIC
# A formation switch across daemons (switch_id 0: none)
uint32 switch_id
string switch_formation
SwitchPath[] switch_paths         # the follower daemons' drones
float64 switch_duration           # s, the whole switch
bool switch_go                    # every follower daemon acked: fly from the start
float64 switch_start_offset       # s: the start - this share's capture time
bool switch_formup                # the switch is a form-up (switch_id 0: the sender plans one)
FollowerDrone[] followers         # the sender's own followers (leader frame: where, slot)
uint32 followers_total            # the sender's drones (its leader too); followers: the first 16
