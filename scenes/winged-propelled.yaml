# The paper's Fig. 30: the winged model propelled through a particle field, 4,129 particles in
# all: the model's 169 and a floating 22 x 18 x 10 field of 3,960. A 6 N thrust along the nose
# (`frame: body`, shared by mass) drives it in from 2 m/s; the field takes up part of the
# impulse and the model leaves the far side at about 5 m/s. One thread: the two cores here are
# shared, and numba's threads then wait on each other (a 4,129-particle step took 15 times as
# long on two threads).
# Full run (50 frames, 1 s): 22 s on two cores shared with other work.
scene:
  name: winged-propelled
  description: A winged model driven by a body-frame thrust ploughs through a floating field; 4,129 particles in all.
  seed: 30

time:
  frames: 50
  frame_time: 0.02          # 1 s

integrator: {method: velocity-verlet, step: fixed, dt: 2.0e-4}
backend: {skin: 0.5, threads: 1}

materials:
  hull: {radius: 0.003, mass: 0.01}
  grain: {radius: 0.03, mass: 0.001}

nodes:
  - name: field             # 22 x 18 x 10 = 3,960 grains 0.1 m apart
    kind: block
    material: grain
    size: [2.2, 1.8, 1.0]
    spacing: 0.1
    jitter: 0.01
  - name: pegasus           # 169 particles, 284 faces; nose 0.1 m before the field
    kind: winged
    material: hull
    length: 1.0
    spacing: 0.08
    transform: {translate: [-1.65, 0, 0.02]}
    velocity: [2.0, 0, 0]
    binders: {connect: within, distance: 0.6, stiffness: 500.0, damping: 0.2}

dynamics:         # no gravity: the field floats
  repulsion: {stiffness: 1.0e4, restitution: 0.8}
  binders: {}
  face: {}

controllers:
  - type: impulse           # 6 N along the nose, turning with the model, shared by mass
    nodes: [/pegasus]
    frame: body
    direction: [1, 0, 0]
    force: 6.0
