# The NDP riser at its 22 tow speeds, for `riser sweep config/ndp_validation.yaml` and
# `python docs/viv_validation.py` (docs/viv_validation.md). Each case is one speed and one
# coefficient set of the synchronisation model: `generic` (blind to these tests) and
# `ulveseter2019` (fitted to them: an implementation check). Units in brackets.
base: ndp_riser.yaml        # the towed riser, relative to this file
duration: 30.0              # [s] simulated per case
transient: 10.0             # [s] skipped by the statistics
sample_rate: 200.0          # [Hz] output samples (the in-line response reaches 25.5 Hz)
set:
  viv.enabled: true
product:
  current.speed: [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7,
                  1.8, 1.9, 2.0, 2.1, 2.2, 2.3, 2.4]
  viv.coefficients: [generic, ulveseter2019]
  viv.drag_amplification: [none, chaplin]
