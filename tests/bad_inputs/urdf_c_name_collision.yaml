# BAD: the URDF's joints 'elbow.1' and 'elbow-1' have the same C name 'elbow_1'.
version: 1
name: urdf_arm
urdf: urdf/urdf_c_name_collision.urdf
default_limits: {velocity: 5.0, acceleration: 50.0}
controller:
  lambda: 10
  F: 1
  K: 1
  sample_time: 0.001
  measured: [q, qd]
