# BAD: the knee is torque driven while the hip is pneumatic (they may mix), but lambda1 has one value
# per joint: in a robot whose orders mix it has one per third-order joint.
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
    actuator: {type: torque, torque: {min: -15, max: 15}}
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
    # A1: true structure, 30 % errors on the actuator (J-hat = 1.3 J, B-hat = B/1.3, E-hat = 1.3 E)
    scale: {J: 1.3, B: 0.7692307692307692, E: 1.3}
