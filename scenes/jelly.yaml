# A soft jelly: a cubic block of particles held together by binders along its lattice edges
# and diagonals, dropped onto a fixed bed of particles. It lands, squashes, wobbles and settles.
scene:
  name: jelly
  description: A block of particles bound into a soft jelly by binders, dropped onto a fixed bed.
  seed: 1

time:
  frames: 60
  frame_time: 0.02          # s per frame: 1.2 s in all

integrator:
  method: semi-implicit-euler
  step: fixed
  dt: 2.0e-4                # s

materials:
  jelly: {radius: 0.05, density: 1000}
  stone: {radius: 0.05, density: 2500}

nodes:
  - name: bed
    kind: bed                 # fixed by default
    material: stone
    size: [1.6, 1.6, 0.1]     # one layer of 16 x 16 particles, centres at z = 0
  - name: jelly
    kind: block
    material: jelly
    shape: box
    size: [0.6, 0.6, 0.6]     # 6 x 6 x 6 particles at spacing 0.1
    transform:
      translate: [0.0, 0.0, 0.55]
      rotate: [0, 0, 20]
    velocity: [0.0, 0.0, -1.0]
    binders:
      connect: lattice        # grid neighbours plus face and body diagonals
      stiffness: 400.0        # N/m
      damping: 0.05           # N s/m

dynamics:
  repulsion: {stiffness: 2.0e4, restitution: 0.3}
  binders: {}
  gravity: {g: [0, 0, -9.81]}

output:
  every: 1
