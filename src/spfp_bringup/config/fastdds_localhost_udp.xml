<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS (2.x) on this machine only, over UDP on the loopback interface, without shared memory.
     `./spfp launch --transport udp` uses it for the processes it starts. A stopped process cannot then
     hold a shared-memory port's lock and block its publishers (docs/status.md).
     Use it together with ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET: with LOCALHOST, rmw_fastrtps sets the
     transports itself (shared memory included) and this profile's are not used. Discovery stays on the
     loopback interface all the same: unicast only, to 127.0.0.1. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>spfp_loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <!-- the participants on 127.0.0.1 that discovery tries (participant ids 0..31) -->
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="spfp_localhost_udp" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>spfp_loopback_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <discovery_config>
          <!-- announced every 0.25 s (Fast DDS: 3 s): a participant that starts later, such as a command's
               (`./spfp node list`, `param set`), discovers this one within about that -->
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>250000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
        <!-- a unicast locator of our own: no multicast discovery locator is created -->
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
</profiles>
