# smcgen tune on the combined rig (docs/tune.md, docs/rig.md): case A2
# (examples/pneumatic_leg_observer.yaml, measured [q], the sliding-mode observer) with A1's
# scenario, the issue's rig requirements and the combined rig of studies/tune/leg_a1_rig.yaml.
# Case study A: the LRP pneumatic robot leg (docs/case-studies.md), scenario A2:
# only q is measured; the sliding-mode observer (0.4.2) estimates qd and qdd (equations.md §4).
# Planar 2-link chain in the x-z plane, joints about y, hanging under gravity:
# q = 0 has both links pointing down (-z), angles measured from the downward vertical.
version: 1
name: pneumatic_leg_observer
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
  measured: [q]
  nominal:
    # As A1: true structure, 30 % errors on the actuator (J-hat = 1.3 J, B-hat = B/1.3, E-hat = 1.3 E)
    scale: {J: 1.3, B: 0.7692307692307692, E: 1.3}
  observer:
    # Gamma1 = 3 w0, Gamma2 = 3 w0^2, Gamma3 = w0^3 with w0 = 100 1/s: (p + w0)^3, a triple pole at -100
    Gamma1: 300
    Gamma2: 30000
    Gamma3: 1000000
    lambda1: 0.001       # Lambda1-o [rad/s]
    lambda2: 0.05        # Lambda2-o [rad/s^2]; Lambda2-o / Lambda1-o = 50 1/s bounds x3-tilde by (0.4.7)
    lambda3: 2           # Lambda3-o [rad/s^3], constant
    beta02: 0            # no robustifying term v
    switching: sat
    phi: 1.0e-3          # boundary layer of sat(x1-tilde / phi) [rad]: above one encoder count (3.8e-4 rad)
    method: euler
    substeps: 10         # 10 explicit Euler sub-steps of 0.1 ms per sample
scenario:
  duration: 4.0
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
