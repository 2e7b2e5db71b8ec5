# The leg of case study A (docs/case-studies.md) driven by direct torque actuators:
# relative degree 2, law of docs/equations.md §3.2. Same bodies, frames, friction and limits as
# pneumatic_leg.yaml; q = 0 has both links pointing down (-z), angles from the downward vertical.
version: 1
name: torque_leg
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
    actuator: {type: torque, torque: {min: -15, max: 15}}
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
  lambda: [20, 20]                # s = e_dot + 20 e: error pole at -20 1/s
  # F + K/phi = (12, 6) N m s/rad inside the boundary layer: the sampled surface loop's spectral
  # radius rho(T_s M(0)^-1 (F + K/phi)) is about 1.1, below the limit 2 (docs/equations.md §3.3).
  # (F = [5, 3] gave 0.99 % tracking error on joint 1, too close to the 1 % requirement.)
  F: [10, 4]
  K: [1, 1]                       # N m; covers the ~0.6 N m model error of the 30 % mass error
  phi: 0.5                        # rad/s
  switching: sat
  sample_time: 0.001
  measured: [q, qd]
  nominal:
    # 30 % heavier bodies than the truth (same geometry): m-hat = 1.3 m, I-hat = 1.3 I.
    scale: {mass: 1.3, inertia: 1.3}
# Analysis only (docs/analysis.md; no effect on the generated code).
scenario:
  duration: 4.0
  reference: {type: sine, amplitude: 0.2, omega: 3.141592653589793}
requirements:
  after: 1.0
  max_error: 0.002
uncertainty: {mass: 0.1, inertia: 0.1, viscous: 0.5}
