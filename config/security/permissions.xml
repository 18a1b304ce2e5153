<?xml version="1.0" encoding="UTF-8"?>
<!--
  A template of the DDS Security permissions for riser_ros under SROS2 (docs/security.md).

  Three enclaves, each an identity with its own certificate (subject CN = the enclave path, as
  `ros2 security create_enclave` makes it):
    /riser_ros/riser_node  the node: subscribes to its inputs, publishes its outputs, serves
                           ~/reset, ~/pause, ~/record and its parameter services
    /riser_ros/inputs      riser_scenario (or the vessel's systems): publishes the inputs
    /riser_ros/operator    the operator: reads the outputs, calls the services, sets parameters
  Anyone else holds no grant and cannot join the domain (with the governance's
  enable_join_access_control), or joins but may neither publish nor call.

  Topic names are DDS names: a ROS topic /x is "rt/x"; the request and reply of a service
  /node/srv are "rq/node/srvRequest" and "rr/node/srvReply". This file is for the node at the
  root namespace on ROS_DOMAIN_ID 42: change <id> (and the names, for a namespace) to yours.
  Sign it with the keystore's permissions CA into each enclave's permissions.p7s.
-->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="/riser_ros/riser_node">
      <subject_name>CN=/riser_ros/riser_node</subject_name>
      <validity>
        <not_before>2025-01-01T00:00:00</not_before>
        <not_after>2035-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains><id>42</id></domains>
        <publish>
          <topics>
            <topic>rt/displacements</topic>
            <topic>rt/bending_moments</topic>
            <topic>rt/tension</topic>
            <topic>rt/fatigue</topic>
            <topic>rt/viv_state</topic>
            <topic>rt/node_elevations</topic>
            <topic>rt/riser_marker</topic>
            <topic>rt/diagnostics</topic>
            <topic>rt/clock</topic>
            <topic>rt/rosout</topic>
            <topic>rt/parameter_events</topic>
            <topic>ros_discovery_info</topic>
            <topic>rr/riser_node/*Reply</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>rt/current</topic>
            <topic>rt/current_profile</topic>
            <topic>rt/flow_rate</topic>
            <topic>rt/top_tension</topic>
            <topic>rt/vessel_offset</topic>
            <topic>rt/clock</topic>
            <topic>rt/parameter_events</topic>
            <topic>ros_discovery_info</topic>
            <topic>rq/riser_node/*Request</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
    <grant name="/riser_ros/inputs">
      <subject_name>CN=/riser_ros/inputs</subject_name>
      <validity>
        <not_before>2025-01-01T00:00:00</not_before>
        <not_after>2035-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains><id>42</id></domains>
        <publish>
          <topics>
            <topic>rt/current</topic>
            <topic>rt/current_profile</topic>
            <topic>rt/flow_rate</topic>
            <topic>rt/top_tension</topic>
            <topic>rt/vessel_offset</topic>
            <topic>rt/rosout</topic>
            <topic>rt/parameter_events</topic>
            <topic>ros_discovery_info</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>rt/clock</topic>
            <topic>rt/parameter_events</topic>
            <topic>ros_discovery_info</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
    <grant name="/riser_ros/operator">
      <subject_name>CN=/riser_ros/operator</subject_name>
      <validity>
        <not_before>2025-01-01T00:00:00</not_before>
        <not_after>2035-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains><id>42</id></domains>
        <publish>
          <topics>
            <topic>rq/riser_node/*Request</topic>
            <topic>rt/rosout</topic>
            <topic>rt/parameter_events</topic>
            <topic>ros_discovery_info</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>rr/riser_node/*Reply</topic>
            <topic>rt/displacements</topic>
            <topic>rt/bending_moments</topic>
            <topic>rt/tension</topic>
            <topic>rt/fatigue</topic>
            <topic>rt/viv_state</topic>
            <topic>rt/node_elevations</topic>
            <topic>rt/riser_marker</topic>
            <topic>rt/diagnostics</topic>
            <topic>rt/clock</topic>
            <topic>rt/rosout</topic>
            <topic>rt/parameter_events</topic>
            <topic>ros_discovery_info</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
