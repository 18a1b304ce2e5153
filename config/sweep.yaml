# A sweep for `riser sweep config/sweep.yaml`: the Delta Flume riser with VIV on, over a current
# scatter diagram (speed x direction bins and their probabilities of occurrence, summing to 1).
# Each bin is one case of `duration` simulated seconds; the long-term fatigue damage per node is
# sum_i p_i D_i over the bins. Units in brackets; dotted keys as in docs/configuration.md.
base: riser.yaml            # the base parameter file, relative to this file
duration: 60.0              # [s] simulated per case
transient: 20.0             # [s] skipped by the statistics and the fatigue count
sample_rate: 50.0           # [Hz] output samples per simulated second
set:                        # overrides for every case
  viv.enabled: true
  solver.n_elements: 60
  solver.dt: 0.0005         # [s] below T_s / 200 at 0.8 m/s (0.88 ms)
scatter:
  speeds: [0.2, 0.4, 0.6, 0.8]      # [m/s] over the current band (current.z_min..z_max)
  directions: [0.0, 45.0]           # [deg] from +x
  probability:                      # rows: speeds; columns: directions
    - [0.20, 0.10]
    - [0.25, 0.15]
    - [0.12, 0.08]
    - [0.06, 0.04]
# Instead of `scatter`, a cartesian product of overrides:
#   product:
#     current.speed: [0.2, 0.4, 0.6, 0.8]
#     riser.top_tension: [800.0, 1200.0]
# or an explicit list (a `profile` is the case's current.profile, rows z [m], c_x, c_y [m/s]):
#   cases:
#     - {name: uniform, set: {current.speed: 0.5}, probability: 0.6}
#     - {name: sheared, profile: [[0.0, 0.2, 0.0], [13.12, 0.8, 0.0]], probability: 0.4}
