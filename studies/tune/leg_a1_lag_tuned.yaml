# smcgen tune on A1 with a 10 ms first-order valve lag (docs/tune.md, docs/rig.md): the shipped A1 leg
# (examples/pneumatic_leg.yaml) with issue 20's 10 ms lag, the issue's rig requirements (1 % of the
# peak, 5 % saturated, 0.5 mA chatter), A1's uncertainty and the lag's time constant within 10 %.
# A1's gains limit-cycle on it; the scalar rig loop's limit accepted them, tune's whole-loop limit does not.
# The gains: `smcgen tune studies/tune/leg_a1_lag.yaml --samples 40 --validate 200 --budget 150` (seed 0).
# Case study A: the LRP pneumatic robot leg (docs/case-studies.md), scenario A1.
# Planar 2-link chain in the x-z plane, joints about y, hanging under gravity:
# q = 0 has both links pointing down (-z), angles measured from the downward vertical.
version: 1
name: pneumatic_leg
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
  lambda1: [52.46, 90.87]
  lambda2: [1078.0, 1610.0]
  F: [4.916, 0.9044]
  K: [1.916, 3.491]
  phi: [0.766, 2.046]
  switching: sat
  sample_time: 0.001
  measured: [q, qd, qdd]
  nominal:
    # A1: true structure, 30 % errors on the actuator (J-hat = 1.3 J, B-hat = B/1.3, E-hat = 1.3 E)
    scale: {J: 1.3, B: 0.7692307692307692, E: 1.3}
# Analysis only (docs/analysis.md; no effect on the generated code): the A1 run, what it must
# achieve, and how far the real plant may be from the values above.
scenario:
  duration: 4.0
  reference: {type: sine, amplitude: 0.2, omega: 3.141592653589793}   # q_d = 0.2 sin(pi t)
requirements:
  after: 1.0                  # the start-up transient is excluded
  max_error: 0.002            # 1 % of the amplitude
  max_saturated_share: 0.05
  max_chattering: 5.0e-4      # mean |di| per sample 0.5 mA
uncertainty: {mass: 0.1, inertia: 0.1, viscous: 0.5, J: 0.1, B: 0.2, E: 0.2, rig: {valve: 0.1}}
# The test rig (docs/rig.md): issue 20's first-order lag alone.
rig:
  valve: {time_constant: 0.01}
