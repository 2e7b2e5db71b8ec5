# BAD: the elbow is torque driven while the shoulder is hydraulic (they may mix), and the
# elbow's second-order surface has no lambda.
version: 1
name: hydraulic_arm
gravity: [0, 0, -9.81]
joints:
  - name: shoulder
    type: revolute
    axis: [0, 1, 0]
    body:
      mass: 14.0
      com: [0, 0, -0.30]          # half of the 0.60 m link
      inertia: {ixx: 0.42, iyy: 0.42, izz: 0.0112}   # m L^2/12 transverse, m r^2/2 along (r = 0.04 m)
    friction: {viscous: 20.0}
    limits: {position: [-1.0, 1.0], velocity: 3.0, acceleration: 100.0}
    actuator: &valve
      type: hydraulic
      supply_pressure: 175.0e+5   # P_s [Pa]
      density: 870.0              # rho [kg/m^3]
      bulk_modulus: 7.0e+8        # beta0 [Pa]
      discharge_coefficient: 0.61 # C_d
      spool_diameter: 0.004       # d_1 [m]
      valve_gain: 1.0e-3          # K_i [m/V]
      leakage: 1.0e-12            # k_f [m^3/(s Pa)]
      oil_volume: 3.0e-4          # V_t [m^3]
      piston_area: 8.0e-4         # A_2 [m^2]
      l_a: 0.35                   # [m]
      l_b: 0.08                   # [m]
      theta0: 1.3                 # [rad]: theta = q + 1.3 stays inside (0, pi) over the range
      input: {min: -1.0, max: 1.0}   # valve input [V]
  - name: elbow
    type: revolute
    axis: [0, 1, 0]
    xyz: [0, 0, -0.60]            # end of the upper link
    body:
      mass: 9.0
      com: [0, 0, -0.275]
      inertia: {ixx: 0.226875, iyy: 0.226875, izz: 0.0072}
    friction: {viscous: 10.0}
    limits: {position: [-1.0, 1.0], velocity: 3.0, acceleration: 100.0}
    actuator: {type: torque, torque: {min: -100, max: 100}}
controller:
  lambda1: 40
  lambda2: 400
  F: [50, 50]
  K: [10, 10]
  phi: 0.05
  switching: sat
  sample_time: 0.001
  measured: [q, qd, qdd]
  nominal:
    # B1: full structure (hydraulic B(q, qd), E(q), valve nonlinearity inverted), with the
    # leakage term of B-hat, E-hat and k-hat_o all 30 % high.
    gain: full
    scale: {leakage: 1.3, E: 1.3, k_o: 1.3}
