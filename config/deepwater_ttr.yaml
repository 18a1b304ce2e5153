# A field-scale top-tensioned riser (docs/physics.md §2): 10 3/4 in steel pipe in 1500 m of sea water,
# oil-filled, 20 MPa at the top, effective top tension 1.3 x the submerged weight, sheared current.
# Derived numbers (from D_o = 0.273 m, D_i = 0.229 m, E = 207 GPa, steel 7850 kg/m^3):
#   A_s = 0.017348 m^2, I = 1.37666e-4 m^4, EI = 2.84969e7 N m^2, EA = 3.59101e9 N, m_s = 136.18 kg/m
#   m_i = 32.95 kg/m (oil 800 kg/m^3), w_s = 1070.6 N/m, submerged weight 1.6059 MN
#   T_e,top = 1.3 x 1.6059 MN = 2.0876 MN; wall top tension = T_e,top + p_i A_i = 2.0876 + 0.8237 MN
riser_node:
  ros__parameters:
    riser:
      length: 1500.0                # [m]
      outer_diameter: 0.273         # [m]
      inner_diameter: 0.229         # [m]
      bending_stiffness: 2.84969e+07  # [N m^2]
      axial_stiffness: 3.59101e+09  # [N]
      youngs_modulus: 2.07e+11      # [Pa]
      yield_stress: 4.48e+08        # [Pa] API 5L X65 (the limit of plausible stress and top tension)
      mass_per_length: 136.18       # [kg/m] steel only ...
      mass_includes_contents: false # ... the oil is added from fluid.contents_density
      top_tension: 2.9113e+06       # [N] wall tension at the top
      internal_pressure_top: 2.0e+07  # [Pa]
      external_pressure_top: 0.0    # [Pa] top pin at the surface
      damping_ratio: 0.005          # [-]
    fluid:
      water_density: 1025.0         # [kg/m^3] sea water
      contents_density: 800.0       # [kg/m^3] oil
      gravity: 9.81                 # [m/s^2]
    hydro:
      drag_coefficient: 1.0         # [-]
      added_mass_coefficient: 1.0   # [-]
    current:
      speed: 0.0                    # [m/s] (unused: the profile below is set)
      direction: 0.0                # [deg]
      z_min: 0.0                    # [m]
      z_max: -1.0                   # [m] (whole length)
      profile: [0.0, 0.1, 0.0,  750.0, 0.3, 0.0,  1300.0, 0.7, 0.1,  1500.0, 1.0, 0.2]  # [z, c_x, c_y]
    flow:
      rate: 0.0                     # [m^3/s]
      ramp_time: 10.0               # [s]
    viv:
      enabled: false
    solver:
      n_elements: 200               # [-]
      dt: 0.005                     # [s]
      rho_inf: 0.8                  # [-]
    node:
      publish_rate: 10.0            # [Hz]
      realtime_factor: 1.0          # [-]
    recording:
      enabled: true
      directory: runs
    analysis:
      transient: 60.0               # [s]
