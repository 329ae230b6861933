<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS profile of the shems nodes' writers, loaded by shems_msgs_py.node.init when the user has given no
     profile of their own (FASTRTPS_DEFAULT_PROFILES_FILE / FASTDDS_DEFAULT_PROFILES_FILE unset) and the rmw is
     Fast DDS. One setting only: a reliable writer's heartbeat every 0.1 s instead of Fast DDS's 3 s. A reader
     acknowledges (or asks for a repair) when a heartbeat asks, and a writer with more than one reader sends
     heartbeats only at that period, so at 3 s every node's final wait for its readers' acknowledgements took up
     to 3 s after the run, and a lost sample waited as long for its repair. The ROS QoS of every topic
     (reliability, durability, history, depth, liveliness) is set by the node as before and is not in this file. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="shems_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
