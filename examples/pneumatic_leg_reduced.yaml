# Case study A: the LRP pneumatic robot leg (docs/case-studies.md), scenario A3:
# A2 (only q measured, observer (0.4.2)) with the chapter's reduced nominal model, C-hat = 0 and
# M-hat = diag(M(0)) constant, in the law and in the observer's f4-hat. Gains: docs/observer.md.
# Planar 2-link chain in the x-z plane, joints about y, hanging under gravity:
# q = 0 has both links pointing down (-z), angles measured from the downward vertical.
version: 1
name: pneumatic_leg_reduced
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
  # Gains from the A3 search (studies/a3_search.py, docs/observer.md): A2's gains saturate and lose
  # tracking on this model; a stiffer hip surface (double pole at -30 instead of -20) and a knee
  # surface with poles -13.3 and -106.7 (instead of -11.5 and -78.5), with a faster observer.
  # Without noise every A2 bound holds; with noise tracking holds but the command chatters.
  lambda1: [60, 120]
  lambda2: [900, 1600]
  F: [10, 5]
  K: [5, 5]
  phi: 1.0
  switching: sat
  sample_time: 0.001
  measured: [q]
  nominal:
    # The chapter's reduced model, with A1's 30 % errors on the actuator
    C: zero
    M: constant_diagonal
    scale: {J: 1.3, B: 0.7692307692307692, E: 1.3}
  observer:
    # Triple poles at -w0 with w0 = (200, 300) 1/s: the model error of f4-hat is large, so the
    # observer must be faster than A2's (w0 = 100), but w0 T_s stays <= 0.3 (held measurement).
    Gamma1: [600, 900]
    Gamma2: [120000, 270000]
    Gamma3: [8000000, 27000000]
    # Sliding gains 500 times A2's and a 10 times thicker layer: the same without noise, but with
    # measurement noise the loop keeps tracking (with A2's it falls into a saturating cycle).
    lambda1: 0.5         # Lambda1-o [rad/s]
    lambda2: 25          # Lambda2-o [rad/s^2]
    lambda3: 500         # Lambda3-o [rad/s^3], constant
    beta02: 0
    switching: sat
    phi: 1.0e-3          # [rad]
    method: euler
    substeps: 10
