# Benchmark case of issue 5: ur5_pneumatic.yaml with only q measured and the observer of
# docs/equations.md §4 (1 RK4 sub-step per sample). A UR5 (URDF from example-robot-data, examples/urdf/ur5_robot.urdf) driven by pneumatic
# actuators (docs/equations.md §2.1): the relative-degree-3 law on a 6-joint arm.
version: 1
name: ur5_pneumatic_observer
urdf: urdf/ur5_robot.urdf
default_actuator: {type: pneumatic, J: 75000, B: 10, E: 300, current: {min: -0.02, max: 0.02}}
default_limits: {acceleration: 20}
joints:
  # Wrist actuators: J i_max / B = 28 N m, the URDF's effort limit (shoulders and elbow 150 N m).
  wrist_1_joint: {actuator: {type: pneumatic, J: 14000, B: 10, E: 60, current: {min: -0.02, max: 0.02}}}
  wrist_2_joint: {actuator: {type: pneumatic, J: 14000, B: 10, E: 60, current: {min: -0.02, max: 0.02}}}
  wrist_3_joint: {actuator: {type: pneumatic, J: 14000, B: 10, E: 60, current: {min: -0.02, max: 0.02}}}
controller:
  # Surface poles: a double pole at -20 1/s per joint. F + K/phi follows M's diagonal (4.4 down
  # to 0.017 kg m^2 at q = 0): the sampled surface loop's radius rho(T_s M^-1 Phi (F + K/phi)),
  # Phi = 1/1.3, is at most about 1.2 over random q, below the limit 2 (docs/equations.md §3.3).
  lambda1: 40
  lambda2: 400
  F: [200, 200, 100, 20, 20, 5]
  K: [50, 50, 25, 5, 5, 1]
  phi: 1.0
  switching: sat
  sample_time: 0.001
  measured: [q]
  nominal:
    scale: {J: 1.3, B: 0.7692307692307692, E: 1.3}
  observer:
    Gamma1: 300
    Gamma2: 30000
    Gamma3: 1000000
    lambda1: 0.001
    lambda2: 0.05
    lambda3: 2
    beta02: 0
    switching: sat
    phi: 1.0e-4
    method: rk4
    substeps: 1
