# BAD: the URDF's link 'upper' has an inertia tensor with a negative principal moment.
version: 1
name: urdf_arm
urdf: urdf/urdf_negative_moment.urdf
default_limits: {velocity: 5.0, acceleration: 50.0}
controller:
  lambda: 10
  F: 1
  K: 1
  sample_time: 0.001
  measured: [q, qd]
