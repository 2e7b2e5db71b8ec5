# Case study A: the LRP pneumatic robot leg (docs/case-studies.md), A2's file with what a rig measures:
# encoders (q) and the cylinders' differential pressure (tau); the model-based estimator of
# docs/estimator.md estimates qd and qdd (qdd from tau through the rigid-body model).
# Planar 2-link chain in the x-z plane, joints about y, hanging under gravity:
# q = 0 has both links pointing down (-z), angles measured from the downward vertical.
version: 1
name: pneumatic_leg_tau
gravity: [0, 0, -9.81]
joints:
  - name: hip
    type: revolute
    axis: [0, 1, 0]
    body:
      mass: 1.5
      com: [0, 0, -0.15]          # half of the 0.30 m link
      inertia: {ixx: 0.01125, iyy: 0.01125, izz: 0.0003}   # m(2l)^2/12 transverse, m r^2/2 along
    friction: {viscous: 0.05}
    limits: {position: [-1.5, 1.5], velocity: 5.0, acceleration: 100.0}
    actuator: {type: pneumatic, J: 4000, B: 10, E: 17, current: {min: -0.02, max: 0.02}}
  - name: knee
    type: revolute
    axis: [0, 1, 0]
    xyz: [0, 0, -0.30]            # end of the upper link
    body:
      mass: 1.0
      com: [0, 0, -0.125]
      inertia: {ixx: 0.005208333333333333, iyy: 0.005208333333333333, izz: 0.0002}
    friction: {viscous: 0.03}
    limits: {position: [-2.0, 2.0], velocity: 5.0, acceleration: 100.0}
    actuator: {type: pneumatic, J: 3000, B: 10, E: 12, current: {min: -0.02, max: 0.02}}
controller:
  lambda1: [40, 90]
  lambda2: [400, 900]
  F: [10, 5]
  K: [5, 5]
  phi: 1.0
  switching: sat
  sample_time: 0.001
  measured: [q, tau]
  nominal:
    # As A1: true structure, 30 % errors on the actuator (J-hat = 1.3 J, B-hat = B/1.3, E-hat = 1.3 E);
    # the estimator does not use them (tau is measured), the law does.
    scale: {J: 1.3, B: 0.7692307692307692, E: 1.3}
  estimator:
    # Gamma1 = 3 w0, Gamma2 = 3 w0^2, Gamma3 = w0^3 with w0 = 30 1/s: a triple pole at -30 (docs/estimator.md:
    # low, so that one encoder count moves the command little; tau carries the fast part of qdd)
    Gamma1: 90
    Gamma2: 2700
    Gamma3: 27000
    method: euler
    substeps: 10         # 10 explicit Euler sub-steps of 0.1 ms per sample
