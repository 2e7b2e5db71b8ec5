# A UR5 (URDF from example-robot-data, examples/urdf/ur5_robot.urdf) with direct torque
# actuators: the default actuator, with the URDF's effort limits as torque ranges.
version: 1
name: ur5_torque
urdf: urdf/ur5_robot.urdf
default_limits: {acceleration: 20}
controller:
  lambda: 20
  # F + K/phi against M's diagonal (about 4.4 down to 0.017 kg m^2 at q = 0): the sampled
  # surface loop's radius rho(T_s M^-1 (F + K/phi)) is at most about 1.1 over random q,
  # below the limit 2 (docs/equations.md §3.3).
  F: [200, 200, 50, 10, 10, 1]
  K: [20, 20, 5, 1, 1, 0.1]
  phi: 0.5
  sample_time: 0.001
  measured: [q, qd]
