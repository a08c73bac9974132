# 64 Lennard-Jones beads drifting in a breeze along x; a gust from 0.2 s to 0.4 s blows them up
# and faster. A bead relaxes to the wind at drag / mass = 5 per second.
scene: {name: breeze, seed: 2}
time: {frames: 30, frame_time: 0.02}
integrator: {method: semi-implicit-euler, step: fixed, dt: 5.0e-4}
materials:
  bead: {radius: 0.04, mass: 0.01}
nodes:
  - {name: cluster, kind: block, material: bead, size: [0.4, 0.4, 0.4], spacing: 0.1, jitter: 0.005}
dynamics:
  lennard-jones: {epsilon: 1.0e-4, sigma: 0.09, cutoff: 0.225}
  wind-drag: {wind: [1.0, 0.0, 0.0], drag: 0.05}
controllers:
  - {type: gust, gust: [3.0, 0.0, 1.0], start: 0.2, end: 0.4}
