# Stick balancing: a 0.32 m stick, 0.23 s delay, the gains of hopf.yaml (kp = 10.2
# m/s^2/rad, kd = 2.5 m/s/rad, ka = 0.1493 m/rad), the hand limited to 10 m/s^2. A lean
# of 0.2 rad recovers; 0.45 rad is past the saddle at 0.239 rad where the saturated hand
# can no longer hold gravity (u_max tanh(kp phi/u_max) = g tan(phi)) and falls at once.
title: "Stick on the fingertip: recovery and fall, l = 0.32 m, tau = 0.23 s"
model: stick
preset: milton2016
parameters: {kp: 10.2, kd: 2.5, ka: 0.1493}
simulate:
  t_end: 20.0               # s
  dt: 0.001                 # s; adjusted to divide tau
  phi0: [0.2, 0.45]         # rad, constant history on [-tau, 0]
  fall_angle: 1.0           # rad: the hand cannot hold more than atan(u_max/g) = 0.8 rad
plot: {zoom: [0.0, 3.0]}    # the first seconds beside the whole run: the fall and the recovery
