# The paper's Fig. 4: the winged model (its Pegasus) flies through a field of 2,048 particles.
# The model is the `winged` generator's (169 vertices, 284 faces); binders join every pair of its
# vertices within 0.6 m, its edges and braces across body and wings (10,833), so it flies as a
# stiff airframe: edge binders alone leave the flat wings free to fold. It coasts at 5 m/s
# through a floating 16 x 16 x 8 field (no gravity); the grains meet its faces through shadow
# particles, are knocked aside and forward, and the model comes out 6 % slower, intact.
# Full run (40 frames, 0.8 s): 27 s on two cores shared with other work.
scene:
  name: winged-field
  description: A braced winged model coasts through a floating field of 2,048 particles and knocks it aside.
  seed: 4

time:
  frames: 40
  frame_time: 0.02          # 0.8 s

integrator: {method: velocity-verlet, step: fixed, dt: 2.0e-4}
backend: {skin: 0.5}        # wide lists: fewer rebuilds as the model moves through

materials:
  hull: {radius: 0.003, mass: 0.01}       # below half the model's closest vertices (7 mm at nose and tail)
  grain: {radius: 0.03, mass: 0.001}

nodes:
  - name: field             # 16 x 16 x 8 grains 0.1 m apart, not touching
    kind: block
    material: grain
    size: [1.6, 1.6, 0.8]
    spacing: 0.1
    jitter: 0.01
  - name: pegasus           # 169 particles, 284 faces; nose 0.2 m before the field
    kind: winged
    material: hull
    length: 1.0
    spacing: 0.08
    transform: {translate: [-1.5, 0, 0.02]}
    velocity: [5.0, 0, 0]
    binders: {connect: within, distance: 0.6, stiffness: 500.0, damping: 0.2}   # 10,833

dynamics:         # no gravity: the field floats
  repulsion: {stiffness: 1.0e4, restitution: 0.8}
  binders: {}
  face: {}
