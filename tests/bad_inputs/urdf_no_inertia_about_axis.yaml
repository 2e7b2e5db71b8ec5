# BAD: the elbow turns its link, a point mass on the elbow's axis, about that axis: M(q) is singular.
version: 1
name: urdf_arm
urdf: urdf/urdf_no_inertia_about_axis.urdf
default_limits: {velocity: 5.0, acceleration: 50.0}
controller:
  lambda: 10
  F: 1
  K: 1
  sample_time: 0.001
  measured: [q, qd]
