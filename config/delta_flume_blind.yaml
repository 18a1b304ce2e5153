# The nine cases of the Delta Flume VIV trial (Chaplin et al. 2005a, b), for the blind
# prediction: `python docs/viv_blind_prediction.py` (or `riser sweep
# config/delta_flume_blind.yaml`). The riser is config/riser.yaml as it is (the default: the
# synchronisation model, ulveseter2019, no drag amplification, the 11.4 kN/m tensioning
# spring); the lower 45 % of the length in the current. Each case sets the trial's speed and
# the still-water tension T_0 whose static state has the run's measured mean top tension T_m:
# T_0 = T_m - k_s dL(T_m), printed by `python docs/viv_blind_prediction.py
# --still-water-tensions` (the T_m are listed there). Units in brackets.
base: riser.yaml
duration: 120.0             # [s] simulated per case
transient: 30.0             # [s] skipped by the statistics
sample_rate: 100.0          # [Hz] output samples (the in-line response reaches ~14 Hz)
cases:                      # name: case (U [m/s], T_m [N])
  - {name: case1, set: {current.speed: 0.16, riser.top_tension: 404.4}}   # 0.16 m/s, 405 N
  - {name: case2, set: {current.speed: 0.21, riser.top_tension: 405.4}}   # 0.21 m/s, 407 N
  - {name: case3, set: {current.speed: 0.31, riser.top_tension: 451.4}}   # 0.31 m/s, 457 N
  - {name: case4, set: {current.speed: 0.40, riser.top_tension: 494.1}}   # 0.40 m/s, 506 N
  - {name: case5, set: {current.speed: 0.54, riser.top_tension: 572.2}}   # 0.54 m/s, 598 N
  - {name: case6, set: {current.speed: 0.60, riser.top_tension: 640.2}}   # 0.60 m/s, 670 N
  - {name: case7, set: {current.speed: 0.70, riser.top_tension: 699.9}}   # 0.70 m/s, 743 N
  - {name: case8, set: {current.speed: 0.85, riser.top_tension: 866.3}}   # 0.85 m/s, 923 N
  - {name: case9, set: {current.speed: 0.95, riser.top_tension: 928.6}}   # 0.95 m/s, 1002 N
