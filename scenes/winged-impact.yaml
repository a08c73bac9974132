# The paper's Fig. 31: a high-energy collision of the winged model with a particle field. The
# braced model strikes a dense block (20 x 20 x 6 touching particles, 2,400) at 30 m/s, 36 times
# the kinetic energy of Fig. 4's pass; the block bursts, particles spray sideways, up, down and
# back, and the model punches through, slowed to about 26 m/s and elastically bent. Stiffer
# contacts and a 4e-5 s step keep the overlaps small at these speeds: no grain tunnels through
# the 3 mm thick faces.
# Full run (50 frames, 0.2 s): 22 s on two cores shared with other work.
scene:
  name: winged-impact
  description: A winged model strikes a dense floating block of particles at 30 m/s; the block bursts into a spray.
  seed: 31

time:
  frames: 50
  frame_time: 0.004         # 0.2 s

integrator: {method: velocity-verlet, step: fixed, dt: 4.0e-5}
backend: {skin: 0.5}

materials:
  hull: {radius: 0.003, mass: 0.01}
  grain: {radius: 0.03, mass: 0.001}

nodes:
  - name: field             # 20 x 20 x 6 touching grains
    kind: block
    material: grain
    size: [1.2, 1.2, 0.36]
    spacing: 0.06
  - name: pegasus           # nose 0.1 m before the block
    kind: winged
    material: hull
    length: 1.0
    spacing: 0.08
    transform: {translate: [-1.2, 0, 0.02]}
    velocity: [30.0, 0, 0]
    binders: {connect: within, distance: 0.6, stiffness: 500.0, damping: 0.2}

dynamics:         # no gravity
  repulsion: {stiffness: 3.0e4, restitution: 0.8}   # 3 x Fig. 4's: overlaps of 5 mm at 30 m/s
  binders: {}
  face: {}
