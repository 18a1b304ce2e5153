# The NDP high-mode VIV riser (Trim, Braaten, Lie & Tognarelli 2005, J. Fluids Struct. 21),
# towed horizontally through still water: docs/viv_validation.md. A ROS 2 parameter file,
# read by `riser sim config/ndp_riser.yaml` and the node alike. Units in brackets.
#
# Towed horizontally, gravity acts across the riser (its sag, about 0.16 m, is neglected):
# fluid.gravity is 0, so the tension is uniform along the length. The tow speed is the
# uniform current over the whole length. The tension came from clump weights, 4067 to 6285 N
# over the speeds: modelled as 4 kN in still water with an axial spring of 3.5 kN/m in series
# (riser.top_spring), so that it rises as the drag bows the riser.
riser_node:
  ros__parameters:
    riser:
      length: 38.0                  # [m] between the pinned (universal) joints
      outer_diameter: 0.027         # [m] D
      inner_diameter: 0.021         # [m] bore (ASSUMPTION: a 3 mm wall; with EA below it gives
                                    #     E = 36 GPa and EI = 596 N m^2, the published 598.8)
      bending_stiffness: 598.8      # [N m^2] EI
      axial_stiffness: 8.19e+06     # [N] EA
      youngs_modulus: 3.62e+10      # [Pa] E = EA / wall area (fibreglass), for the stresses
      mass_per_length: 0.933        # [kg/m] flooded: structure and the water inside
      mass_includes_contents: true
      top_tension: 4000.0           # [N] in still water
      top_spring: 3500.0            # [N/m] the rig's axial spring in series
      damping_ratio: 0.0            # [-] not published: no structural damping
    fluid:
      water_density: 1000.0         # [kg/m^3] fresh water
      contents_density: 1000.0      # [kg/m^3] water inside
      gravity: 0.0                  # [m/s^2] towed horizontally: no gravity along the axis
    hydro:
      drag_coefficient: 1.2         # [-] C_D
      added_mass_coefficient: 1.0   # [-] C_a
    current:
      speed: 1.0                    # [m/s] tow speed, over the whole length
      direction: 0.0                # [deg]
      z_min: 0.0
      z_max: -1.0                   # [m] < 0: the whole length
    viv:
      enabled: true
      model: synchronisation
      coefficients: ulveseter2019   # fitted to these tests (docs/viv_validation.md)
      drag_amplification: none
      rms_window: 2.0               # [s]
    solver:
      n_elements: 200               # [-] 0.19 m: at least 10 per half wave of mode 15
      dt: 0.00025                   # [s] <= 1/200 of the shedding period at 2.4 m/s
    analysis:
      transient: 10.0               # [s]
