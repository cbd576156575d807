<?xml version="1.0" encoding="UTF-8"?>
<!--
  uvms: DDS traffic that never leaves this host (Fast DDS 2.14, the rmw_fastrtps of the ROS wheels).

  The default participant profile replaces Fast DDS's builtin transports (UDPv4 on every interface,
  multicast discovery on 239.255.0.1 bound to 0.0.0.0, shared memory) by two transports: shared
  memory, and UDPv4 limited to the loopback interface. Discovery (metatraffic) uses unicast on
  127.0.0.1 only, no multicast: the participants of a run find each other through the initial
  peers 127.0.0.1, the ports of the first 32 participant ids of the domain (maxInitialPeersRange;
  Fast DDS's default of 4 is fewer than a run's runner, four nodes and a test probe).

  The default data writer profile sends a reliable writer's periodic heartbeat every 100 ms
  instead of Fast DDS's 3 s: a reader acknowledges, and asks again for what it lost, only when a
  heartbeat comes, so a recorder starved of CPU (its shared-memory queue overflowed) got its lost
  samples seconds late, and the plant's wait for acknowledgements at the end of a run took some
  3.5 s instead of about 0.8 s (four 1 s runs, two at a time). uvms_bringup/isolation.py points
  FASTRTPS_DEFAULT_PROFILES_FILE at this file for `uvms run` and the tests; `uvms run --network
  external` leaves it out.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>uvms_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>uvms_udp_loopback</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="uvms_host_only" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>uvms_shm</transport_id>
          <transport_id>uvms_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
    <data_writer profile_name="uvms_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
