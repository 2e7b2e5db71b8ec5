# HyQ on a test stand (trunk fixed, legs in the air), all 12 joints hydraulic as on HyQ2Max:
# hip abduction (HAA) by rotary motors (docs/equations.md §8), hip and knee flexion (HFE, KFE) by
# cylinders on lever arms (§2.2). The URDF is example-robot-data's hyq_no_sensors (Apache-2.0,
# examples/urdf/LICENSES.md); its floating base is read fixed. Every actuator value, where it
# comes from (the HyQ literature or a stated assumption) and why: docs/hyq.md.
version: 1
name: hyq_stand
urdf: urdf/hyq_no_sensors.urdf
default_limits: {acceleration: 200}
# The HAA motors. Fluid and valve, the same on every joint (repeated in the first cylinder, whose
# anchor the others merge): 16 MPa supply, a Moog E024-class servovalve (2.5 l/min at 70 bar
# valve drop for 1 V of normalised input), the chapter's oil constants, 20 cm^3 of oil per actuator.
default_actuator:
  type: hydraulic_rotary
  supply_pressure: 16.0e+6      # P_s [Pa]
  density: 870.0                # rho [kg/m^3]
  bulk_modulus: 7.0e+8          # beta0 [Pa], effective (oil and hoses)
  discharge_coefficient: 0.61   # C_d
  spool_diameter: 0.003         # d_1 [m]
  valve_gain: 8.08e-5           # K_i [m/V]: K_v K_i sqrt(70 bar) = 2.5 l/min at 1 V
  leakage: 2.0e-13              # k_f [m^3/(s Pa)]: 0.19 l/min at 16 MPa
  oil_volume: 2.0e-5            # V_t [m^3]
  displacement: 9.4e-6          # D [m^3/rad]: D P_s = 150 N m, the URDF's effort limit
  input: {min: -1.0, max: 1.0}  # normalised valve input [V]
joints:
  # Cylinders: bore 16 mm, rod 10 mm (the model's one area: the mean of the two, 1.62 cm^2), on a
  # 45 mm crank with the cylinder's far end 0.25 m from the joint: 78 mm of stroke over the
  # 2.09 rad joint range (an 80 mm cylinder). theta0 puts mid-range at theta = pi/2.
  lf_hfe_joint:
    actuator: &cylinder
      type: hydraulic
      supply_pressure: 16.0e+6
      density: 870.0
      bulk_modulus: 7.0e+8
      discharge_coefficient: 0.61
      spool_diameter: 0.003
      valve_gain: 8.08e-5
      leakage: 2.0e-13
      oil_volume: 2.0e-5
      input: {min: -1.0, max: 1.0}
      piston_area: 1.62e-4      # A_2 [m^2]
      l_a: 0.25                 # [m]
      l_b: 0.045                # [m]
      theta0: 1.3963            # [rad]: pi/2 - mid-range (front HFE range [-0.873, 1.222])
  lf_kfe_joint: {actuator: {<<: *cylinder, theta0: 2.9671}}   # front KFE range [-2.443, -0.349]
  rf_hfe_joint: {actuator: {<<: *cylinder, theta0: 1.3963}}
  rf_kfe_joint: {actuator: {<<: *cylinder, theta0: 2.9671}}
  lh_hfe_joint: {actuator: {<<: *cylinder, theta0: 1.7453}}   # hind HFE range [-1.222, 0.873]
  lh_kfe_joint: {actuator: {<<: *cylinder, theta0: 0.1745}}   # hind KFE range [0.349, 2.443]
  rh_hfe_joint: {actuator: {<<: *cylinder, theta0: 1.7453}}
  rh_kfe_joint: {actuator: {<<: *cylinder, theta0: 0.1745}}
controller:
  # Joint order (q): lf_haa, lf_hfe, lf_kfe, rf_..., lh_..., rh_... . Surface: a double pole at
  # -160 1/s on every joint: what the feedback leaves of a model error Delta is about
  # Delta / (F lambda2), and F is capped by the sampling (below), so lambda2 does the rest.
  # F + K/phi follows the inertia each joint moves (M's diagonal about 0.37, 0.24 and
  # 0.026 kg m^2 for HAA, HFE, KFE): the sampled surface loop's radius rho(T_s M^-1 (F + K/phi))
  # is at most 1.8 over the joint box, below the limit 2 (docs/equations.md §3.3; smcgen check).
  lambda1: 320
  lambda2: 25600
  F: [200, 90, 16, 200, 90, 16, 200, 90, 16, 200, 90, 16]
  K: [20, 9, 1.6, 20, 9, 1.6, 20, 9, 1.6, 20, 9, 1.6]
  phi: 1.0
  switching: sat
  sample_time: 0.001
  measured: [q, qd, qdd]
# A trot-like swing in the air: per leg HAA, HFE, KFE sines at 1.5 Hz about a mid-range pose,
# diagonal legs in phase (LF with RH, RF with LH), the two pairs half a period apart, the knee a
# quarter period behind its hip. Faded in over 0.5 s from rest at the offsets.
scenario:
  duration: 3.0
  q0: [-0.2, 0.4, -1.2, -0.2, 0.4, -1.2, -0.2, -0.4, 1.2, -0.2, -0.4, 1.2]
  reference:
    type: sine
    amplitude: [0.1, 0.3, 0.35, 0.1, 0.3, 0.35, 0.1, 0.3, 0.35, 0.1, 0.3, 0.35]
    omega: 9.42477796076938
    offset: [-0.2, 0.4, -1.2, -0.2, 0.4, -1.2, -0.2, -0.4, 1.2, -0.2, -0.4, 1.2]
    # Per joint [rad]: LF and RH legs 0 (their knees -pi/2), RF and LH legs pi (knees pi/2).
    phase: [0, 0, -1.5707963267948966, 3.141592653589793, 3.141592653589793, 1.5707963267948966, 3.141592653589793, 3.141592653589793, 1.5707963267948966, 0, 0, -1.5707963267948966]
    fade_in: 0.5
# The robustness campaign (smcgen robustness, docs/hyq.md): the plant's parameters drawn
# uniformly within these relative bounds around the file's values.
uncertainty:
  mass: 0.1
  inertia: 0.1
  com: 0.05
  viscous: 0.5
  supply_pressure: 0.1
  bulk_modulus: 0.3
  leakage: 0.5
  valve_gain: 0.1
  displacement: 0.05
# A run succeeds when, after the first second, every joint stays within 5 % of its swing
# amplitude and no command saturates.
requirements:
  max_error: [0.005, 0.015, 0.0175, 0.005, 0.015, 0.0175, 0.005, 0.015, 0.0175, 0.005, 0.015, 0.0175]
  after: 1.0
  max_saturated_share: 0.0
