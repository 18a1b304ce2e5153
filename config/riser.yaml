# The Delta Flume laboratory riser (Chaplin et al. 2005, J. Fluids Struct. 21), see docs/physics.md §2.
# A ROS 2 parameter file: `ros2 run riser_ros riser_node --ros-args --params-file config/riser.yaml`
# reads it, and so do `riser modes|static|sim config/riser.yaml`. Units in brackets.
riser_node:
  ros__parameters:
    riser:
      length: 13.12                 # [m] pin to pin
      outer_diameter: 0.028         # [m] hydrodynamic diameter D_o
      inner_diameter: 0.015         # [m] bore D_i (ASSUMPTION: not published)
      structural_outer_diameter: 0.016  # [m] D_s of the tube inside the cover, for the stresses (ASSUMPTION)
      bending_stiffness: 29.88      # [N m^2] EI
      axial_stiffness: 5.88e+06     # [N] EA, as published (the experimenters' pages)
      youngs_modulus: 1.0e+11       # [Pa] E, for the stresses (ASSUMPTION, brass)
      mass_per_length: 1.847        # [kg/m] ...
      mass_includes_contents: true  # ... including the contained water, as published
      top_tension: 1000.0           # [N] wall tension at the top in still water (405 to 1610 N in the tests)
      top_spring: 11400.0           # [N/m] the tensioning spring in series (38.1 kN/m also listed)
      internal_pressure_top: 0.0    # [Pa] gauge
      external_pressure_top: 0.0    # [Pa] gauge
      damping_ratio: 0.0033         # [-] structural, 0.33 % as published (Rayleigh, 1st and 10th modes)
    fluid:
      water_density: 1000.0         # [kg/m^3] fresh water
      contents_density: 1000.0      # [kg/m^3] water inside
      gravity: 9.81                 # [m/s^2]
    hydro:
      drag_coefficient: 1.2         # [-] C_D
      added_mass_coefficient: 1.0   # [-] C_a, over the whole length
    current:
      speed: 0.5                    # [m/s]
      direction: 0.0                # [deg] from +x, counter-clockwise
      z_min: 0.0                    # [m] band in the current: the lower 45 % of the length
      z_max: 5.904                  # [m] 0.45 x 13.12; still water above
      profile: []                   # [z, c_x, c_y] triples [m, m/s, m/s]; replaces the band if set
      profile_interpolation: linear # profile between its points: linear, or bins (held per bin)
    flow:
      rate: 0.0                     # [m^3/s] internal volumetric flow, positive up
      ramp_time: 0.0                # [s] time to reach a new rate (0 = step)
    viv:                            # vortex-induced vibration (docs/physics.md §10)
      enabled: true
      model: synchronisation        # Thorsen's synchronisation model (or facchinetti)
      coefficients: ulveseter2019   # generic, ulveseter2019, andersen2024, thorsen2016, custom
      drag_amplification: none      # none, chaplin (in-line drag) or vandiver (whole drag)
      rms_window: 2.0               # [s] running-RMS time constant (phases, amplitude A/D)
      threshold_speed: 0.05         # [m/s] VIV off where the current is slower
      seed: 0                       # seed of the initial phases along the riser
    solver:
      n_elements: 100               # [-]
      dt: 0.0005                    # [s] fixed step (VIV: <= 1/200 of the shedding period)
      rho_inf: 0.8                  # [-] generalized-alpha spectral radius (1 = Newmark average acc.)
      kernel: compiled              # step kernel: compiled (Numba) or numpy (the reference)
    node:
      publish_rate: 50.0            # [Hz]
      realtime_factor: 1.0          # [-] 1 = wall clock, k = k times faster, 0 = as fast as possible
      max_catchup_steps: 2000       # [-] most solver steps per timer tick
      diagnostics_rate: 1.0         # [Hz]
      publish_clock: true           # publish /clock with the simulated time
    recording:
      enabled: true
      directory: runs               # recordings go to runs/<name>/<name>_0.mcap
      chunk_size: 262144            # [bytes]
    analysis:
      transient: 5.0                # [s] start-up skipped by statistics
    fatigue:                        # hot-spot stress, rainflow and Miner (docs/physics.md §11)
      enabled: true                 # live: the fatigue topic, its /diagnostics and recording
      publish_rate: 1.0             # [Hz] per simulated second
      rate_window: 600.0            # [s] the live damage rate's window
      stress_resolution: 1000.0     # [Pa] stresses rounded to this before counting
      circumferential_points: 8     # [-] hot spots round the wall
      sn_curve: F1                  # DNV-RP-C203 (2016) class, B1 .. W3
      environment: seawater_cp      # air, seawater_cp or free_corrosion
      sn_user: []                   # [log_a1, m1, log_a2, m2, n_switch] (MPa); replaces sn_curve
      scf: 1.0                      # [-] stress concentration factor
      thickness_ref: 0.025          # [m] t_ref of (t / t_ref)^k
      thickness_exponent: 0.0       # [-] k
      dff: 1.0                      # [-] design fatigue factor
      warn_life_years: 25.0         # [year] /diagnostics WARN below this life
    live:                           # the live view in Foxglove (docs/node.md)
      enabled: false                # riser_node serves its recorded topics over WebSocket
      host: 127.0.0.1               # nothing is exposed beyond this machine
      port: 8765                    # 0: a free port (logged)
