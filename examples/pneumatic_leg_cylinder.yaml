# Case study A on first-principles pneumatics (docs/pneumatic_cylinder.md, docs/case-studies.md A7):
# the A1 leg, each joint driven by a double-acting cylinder on a pulley through a four-way
# servo-valve (seed appendix 0.5.1, Table 1), sized so that its null-point linearisation is
# A1's J, B, E (hip 4000, 10, 17; knee 3000, 10, 12). The joint ranges are those the chambers
# allow with room to spare (V0 - D |q| stays above 25 % of V0).
# Planar 2-link chain in the x-z plane, joints about y, hanging under gravity:
# q = 0 has both links pointing down (-z), angles measured from the downward vertical.
version: 1
name: pneumatic_leg_cylinder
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
    limits: {position: [-1.2, 1.2], velocity: 5.0, acceleration: 100.0}
    actuator: &cylinder
      type: pneumatic_cylinder
      displacement: 2.0e-5        # m^3/rad: piston area x pulley radius
      chamber_volume: 32.02e-6    # m^3 at q = 0, dead volume included
      supply_pressure: 6.0e+5     # Pa, absolute
      exhaust_pressure: 1.013e+5  # Pa, absolute
      underlap_area: 4.500e-7     # m^2
      valve_area_gain: 1.1853e-5  # m^2/A
      current: {min: -0.02, max: 0.02}
  - name: knee
    type: revolute
    axis: [0, 1, 0]
    xyz: [0, 0, -0.30]            # end of the upper link
    body:
      mass: 1.0
      com: [0, 0, -0.125]
      inertia: {ixx: 0.005208333333333333, iyy: 0.005208333333333333, izz: 0.0002}
    friction: {viscous: 0.03}
    limits: {position: [-1.2, 1.2], velocity: 5.0, acceleration: 100.0}
    actuator:
      <<: *cylinder
      displacement: 1.5e-5
      chamber_volume: 25.52e-6
      underlap_area: 3.586e-7
      valve_area_gain: 9.445e-6
controller:
  lambda1: [40, 90]
  lambda2: [400, 900]
  F: [10, 5]
  K: [5, 5]
  phi: 1.0
  switching: sat
  sample_time: 0.001
  measured: [q, qd, qdd]
  nominal:
    # A1's errors on the null-point J, B, E the law takes (J-hat = 1.3 J, B-hat = B/1.3, E-hat = 1.3 E)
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
uncertainty: {mass: 0.1, inertia: 0.1, viscous: 0.5, valve_area_gain: 0.1, underlap_area: 0.2, temperature: 0.05}
