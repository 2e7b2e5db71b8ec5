# The Franka Panda (URDF from example-robot-data, examples/urdf/panda.urdf) as a mixed rig:
# pneumatic shoulder and upper arm (joints 1-3, relative degree 3, docs/equations.md §2.1 and §3.1)
# and electric torque-driven elbow and wrist (joints 4-7, relative degree 2, §2.3 and §3.2),
# each joint's sliding surface of its own order (docs/mixed.md). The gripper's fingers are
# locked (closed); joints 4-7 take the default actuator, the URDF's effort limits as ranges.
version: 1
name: panda_mixed
urdf: urdf/panda.urdf
locked: {panda_finger_joint1: 0.0}   # the second finger mimics the first
default_limits: {acceleration: 20}
joints:
  # J i_max / B = 87 N m, the URDF's effort limit of joints 1-3.
  panda_joint1: {actuator: {type: pneumatic, J: 43500, B: 10, E: 300, current: {min: -0.02, max: 0.02}}}
  panda_joint2: {actuator: {type: pneumatic, J: 43500, B: 10, E: 300, current: {min: -0.02, max: 0.02}}}
  panda_joint3: {actuator: {type: pneumatic, J: 43500, B: 10, E: 300, current: {min: -0.02, max: 0.02}}}
controller:
  lambda1: 40                     # joints 1-3: a double pole at -20 1/s
  lambda2: 400
  lambda: 20                      # joints 4-7: a pole at -20 1/s
  # Each loop's mass (docs/mixed.md): M_PP for the pneumatic rows, whose smallest eigenvalue is
  # 0.016 kg m^2 where joints 1 and 3 align, and the Schur complement for the torque rows. With
  # Phi = 1/1.3 the sampled surface loop's radius rho(T_s M_loop^-1 Phi (F + K/phi)) is at most
  # 1.24 over 200 random q, below the limit 2 (docs/equations.md §3.3; smcgen check). F on joints 4
  # and 6 holds the 10 % heavier nominal bodies' gravity error to 1 mrad.
  F: [20, 100, 20, 100, 5, 10, 1]
  K: [5, 20, 5, 10, 1, 2, 0.1]
  phi: 1.0
  switching: sat
  sample_time: 0.001
  measured: [q, qd, qdd]
  nominal:
    scale: {J: 1.3, B: 0.7692307692307692, E: 1.3, mass: 1.1}
# Analysis only (docs/analysis.md; no effect on the generated code).
scenario:
  duration: 3.0
  q0: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
  reference: {type: sine, offset: [0, -0.785, 0, -2.356, 0, 1.571, 0.785], amplitude: 0.1, omega: 3.141592653589793}
requirements:
  after: 1.0
  max_error: 0.002
uncertainty: {mass: 0.1, inertia: 0.1, J: 0.1, B: 0.2, E: 0.2}
