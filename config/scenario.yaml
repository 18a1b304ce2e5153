# riser_scenario schedule (riser_ros/model/runs/schedule.py): scripted steps and ramps of the current and the
# internal flow for riser_node, for the Delta Flume riser of config/riser.yaml.
# Each event: from time t [s], go to the new value over `ramp` [s] (0 = a step), then hold.
# Current: speed [m/s] towards direction [deg from +x, counter-clockwise] (ramped as a vector).
# Flow: rate [m^3/s], positive up (divergence of this riser is near 0.012 m^3/s at 1000 N).
# Not a ROS parameter file: riser_scenario reads it with -p scenario_file:=<path>.
rate: 10.0          # [Hz] publish rate of current and flow_rate
loop: false         # true: restart the schedule every `period` [s]
period: 0.0         # [s] loop period; 0 = the end of the last event (here 65 s)
current:
  - {t: 0.0, speed: 0.2, direction: 0.0}
  - {t: 10.0, speed: 0.5, direction: 0.0}                # step
  - {t: 30.0, speed: 0.8, direction: 30.0, ramp: 10.0}   # ramp in speed and direction
  - {t: 60.0, speed: 0.3, direction: 0.0, ramp: 5.0}
flow:
  - {t: 0.0, rate: 0.0}
  - {t: 20.0, rate: 0.002, ramp: 5.0}                    # 11.3 m/s in the 15 mm bore
  - {t: 45.0, rate: 0.0, ramp: 5.0}
