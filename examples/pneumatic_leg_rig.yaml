# Case study A on the test rig (issue 20; docs/tune.md, "A1 tuned for the combined rig"): A2's leg
# measuring what a rig has, q from encoders and tau from the cylinders' pressures (docs/estimator.md),
# with A1's 30 % actuator-model errors and A1's scenario, on the combined rig below (docs/rig.md).
# The gains are `smcgen tune`'s (seed 0), four runs each from the previous one's gains: from
# studies/tune/leg_tau_rig.yaml (pneumatic_leg_tau.yaml's surface, A6's k1 20, k2 400) with the issue's
# max_chattering 0.5 mA (--range 30 --budget 300), then 0.2 mA, 0.1 mA, 0.1 mA (--range 10, --budget 300,
# 300, 360; the third reached 98 % and wrote nothing, its best started the fourth), so that the valve
# and the delay alone stay under 0.05 mA (docs/tune.md); then, by hand after the estimator's half-sample
# innovation (docs/estimator.md), the hip's k1 x 1.3 (6.428 -> 8.356) so that the 10 ms lag row is under
# issue 20's best column (docs/tune.md). The rig's 100 Hz valve and one-sample delay put
# A1's surface loop past its critical gain (smcgen check), so tune starts from F lowered to it;
# super-twisting's integral w takes up what the slower loop leaves of the model errors.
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
  lambda1: [48.35, 38.15]
  lambda2: [899.4, 5103.0]
  F: [4.713, 1.928]
  switching: super_twisting # docs/equations.md §6.2: continuous command, integral state w
  k1: [8.356, 22.65]
  k2: [581.4, 2803.0]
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
  max_chattering: 1.0e-4      # mean |di| per sample 0.1 mA: the issue's 0.5 mA, tightened (see the header)
uncertainty: {mass: 0.1, inertia: 0.1, viscous: 0.5, J: 0.1, B: 0.2, E: 0.2, rig: {valve: 0.1, damping: 0.1, friction: 0.5}}
# The test rig (docs/rig.md): friction 2 % of the scenario's steady peak |tau| (0.93 / 0.32 N m).
rig:
  valve: {frequency: 100.0, damping: 0.7}
  delay: 0.001
  encoder: {counts: 16384}
  friction: {coulomb: [0.0186, 0.0064], stribeck: [0.0279, 0.0096], stribeck_velocity: 0.05}
