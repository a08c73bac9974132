# The paper's Fig. 29, customisable binders: 1,300 binders, 883 cylinders and 443 particles.
# Five ropes (chains of 20 cylinders) and three curtains (blankets of 6 x 17 particles with
# cylinders on their edges) hang from a rail, a closed box of faces that holds their top
# particles; each node gives its binders their own rest length, stiffness and damping, copied
# into every binder of the node (the binders table's rest, stiffness and damping columns):
#   rope-soft       k = 150 N/m, c = 4.7 N s/m         stretches 0.137 m (m g L (L + 1) / 2k)
#   rope-stiff      k = 600                             a quarter of that
#   rope-short      rest 0.04 m (built 0.05 m apart)    hangs 0.2 m shorter
#   rope-undamped   c = 0                               keeps bouncing
#   rope-braced     binders to the next neighbour too   stiffer by its topology
#   curtain-soft    cross-braced (both diagonals)       the curtains' reference
#   curtain-stiff   k = 600                             a quarter of its stretch
#   curtain-dense   next-neighbour binders too, c = 0   stiffer, and keeps bouncing
# Counts: 5 x 21 + 3 x 102 rope and curtain particles + 32 rail vertices = 443; cylinders
# 5 x 20 + 3 x 261 = 883; binders 4 x 20 + 39 (rope-braced) + 2 x 341 + 499 (curtain-dense) = 1,300.
# Full run (80 frames, 4 s): 9 s on 2 cores.
scene:
  name: binder-rack
  description: Ropes and curtains hung from a rail, each node's binders with their own rest length, stiffness and damping.
  seed: 29

time:
  frames: 80
  frame_time: 0.05          # 4 s

integrator: {step: fixed, dt: 5.0e-4}

materials:
  cloth: {radius: 0.01, mass: 0.01, viscosity: 0.0}
  steel: {radius: 0.005, density: 7800, viscosity: 1.0}   # damps the top particles' rattle in the rail

nodes:
  - name: rail              # 4 cm square, 1.96 m long, 8 x 4 vertices
    kind: box
    material: steel
    size: [1.96, 0.04, 0.04]
    spacing: 0.28
    transform: {translate: [0.05, 0, 1.2]}
  # ropes hang down (-z) from their top particle, which rests on the rail's floor (z = 1.195)
  - name: rope-soft
    kind: chain
    material: cloth
    links: 20
    spacing: 0.05
    transform: {translate: [-0.85, 0, 1.195], rotate: [0, 90, 0]}
    binders: {connect: edges, stiffness: 150.0, damping: 4.7}
  - name: rope-stiff
    kind: chain
    material: cloth
    links: 20
    spacing: 0.05
    transform: {translate: [-0.7, 0, 1.195], rotate: [0, 90, 0]}
    binders: {connect: edges, stiffness: 600.0, damping: 4.7}
  - name: rope-short
    kind: chain
    material: cloth
    links: 20
    spacing: 0.05
    transform: {translate: [-0.55, 0, 1.195], rotate: [0, 90, 0]}
    binders: {connect: edges, rest: 0.04, stiffness: 150.0, damping: 4.7}
  - name: rope-undamped
    kind: chain
    material: cloth
    links: 20
    spacing: 0.05
    transform: {translate: [-0.4, 0, 1.195], rotate: [0, 90, 0]}
    binders: {connect: edges, stiffness: 150.0, damping: 0.0}
  - name: rope-braced       # within 2.5 spacings: the 20 links and the 19 pairs two apart
    kind: chain
    material: cloth
    links: 20
    spacing: 0.05
    transform: {translate: [-0.25, 0, 1.195], rotate: [0, 90, 0]}
    binders: {connect: within, distance: 0.125, stiffness: 150.0, damping: 4.7}
  # curtains: blankets turned upright (their y axis up), top row in the rail
  - name: curtain-soft      # within 1.7 spacings: rows, columns and both diagonals of every cell
    kind: blanket
    material: cloth
    size: [0.25, 0.8, 0]
    spacing: 0.05
    faces: false
    transform: {translate: [0.025, 0, 0.795], rotate: [90, 0, 0]}
    binders: {connect: within, distance: 0.085, stiffness: 150.0, damping: 4.7}
  - name: curtain-stiff
    kind: blanket
    material: cloth
    size: [0.25, 0.8, 0]
    spacing: 0.05
    faces: false
    transform: {translate: [0.425, 0, 0.795], rotate: [90, 0, 0]}
    binders: {connect: within, distance: 0.085, stiffness: 600.0, damping: 4.7}
  - name: curtain-dense     # within 2.1 spacings: also the pairs two apart along rows and columns
    kind: blanket
    material: cloth
    size: [0.25, 0.8, 0]
    spacing: 0.05
    faces: false
    transform: {translate: [0.825, 0, 0.795], rotate: [90, 0, 0]}
    binders: {connect: within, distance: 0.105, stiffness: 150.0, damping: 0.0}

dynamics:
  repulsion: {stiffness: 5.0e3, restitution: 0.3}
  viscosity: {}
  binders: {}
  gravity: {g: [0, 0, -9.81]}
  face: {}                  # the top particles meet the rail's faces
  cylinder: {}              # particles meet the ropes' and curtains' cylinders

output:
  every: 1
