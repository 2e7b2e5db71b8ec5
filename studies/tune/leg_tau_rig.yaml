# The start of examples/pneumatic_leg_rig.yaml (docs/tune.md, "A1 tuned for the combined rig"):
# examples/pneumatic_leg_tau.yaml (A2's leg measuring [q, tau]) with super-twisting from A6's gains
# (k1 20, k2 400), the issue-20 requirements and uncertainty, A1's scenario, and the combined rig.
#   smcgen tune studies/tune/leg_tau_rig.yaml --out examples/pneumatic_leg_rig.yaml --range 30 --budget 300 --validate 500
# Case study A: the LRP pneumatic robot leg (docs/case-studies.md), A2's file with what a rig measures:
# encoders (q) and the cylinders' differential pressure (tau); the model-based estimator of
# docs/estimator.md estimates qd and qdd (qdd from tau through the rigid-body model).
# Planar 2-link chain in the x-z plane, joints about y, hanging under gravity:
# q = 0 has both links pointing down (-z), angles measured from the downward vertical.
version: 1
name: pneumatic_leg_rig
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
  switching: super_twisting # docs/equations.md §6.2: continuous command, integral state w
  k1: 20
  k2: 400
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
scenario:
  duration: 3.0
  reference: {type: sine, amplitude: 0.2, omega: 3.141592653589793}   # q_d = 0.2 sin(pi t)
requirements:
  after: 1.0                  # the start-up transient is excluded
  max_error: 0.002            # 1 % of the amplitude
  max_saturated_share: 0.05
  max_chattering: 5.0e-4      # mean |di| per sample 0.5 mA
uncertainty:
  {mass: 0.1, inertia: 0.1, viscous: 0.5, J: 0.1, B: 0.2, E: 0.2, rig: {valve: 0.1, damping: 0.1, friction: 0.5}}
# The test rig (docs/rig.md): friction 2 % of the scenario's steady peak |tau| (0.93 / 0.32 N m).
rig:
  valve: {frequency: 100.0, damping: 0.7}
  delay: 0.001
  encoder: {counts: 16384}
  friction: {coulomb: [0.0186, 0.0064], stribeck: [0.0279, 0.0096], stribeck_velocity: 0.05}
