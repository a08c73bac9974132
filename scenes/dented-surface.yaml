# The paper's Fig. 28, a deformable surface under a tetrahedron emitter: a surface of faces on
# bound particles (a blanket of 17 x 17 particles and 512 faces, a binder on every edge) is
# held at its four edges by fixed rails (closed boxes of faces around its edge particles; the
# edges may slide along them). From 0.4 s to 1.5 s a tetrahedron emitter drops clusters of ten
# particles, turned at random about its axis, onto the middle: the surface dents under them
# and holds them, and the rails carry their weight. Full run (50 frames, 2.5 s): 16 s on 2 cores.
scene:
  name: dented-surface
  description: Tetrahedral clusters rain onto a deformable surface of faces on bound particles, which dents under them.
  seed: 28

time:
  frames: 50
  frame_time: 0.05          # 2.5 s

integrator: {step: fixed, dt: 5.0e-4}

materials:
  water: {radius: 0.02, density: 1000, viscosity: 0.5}
  skin: {radius: 0.01, mass: 0.01, viscosity: 0.5}
  steel: {radius: 0.005, density: 7800, viscosity: 0.5}

nodes:
  - name: frame             # the surface at z = 0.6, its edge particles inside 4 cm square rails
    kind: group
    transform: {translate: [0, 0, 0.6]}
    children:
      - {name: rail-west, kind: box, material: steel, size: [0.04, 0.84, 0.04], spacing: 0.42,
         transform: {translate: [-0.4, 0, 0]}}
      - {name: rail-east, kind: box, material: steel, size: [0.04, 0.84, 0.04], spacing: 0.42,
         transform: {translate: [0.4, 0, 0]}}
      - {name: rail-south, kind: box, material: steel, size: [0.84, 0.04, 0.04], spacing: 0.42,
         transform: {translate: [0, -0.4, 0]}}
      - {name: rail-north, kind: box, material: steel, size: [0.84, 0.04, 0.04], spacing: 0.42,
         transform: {translate: [0, 0.4, 0]}}
      - name: surface
        kind: blanket
        material: skin
        size: [0.8, 0.8, 0]
        spacing: 0.05
        binders: {connect: edges, stiffness: 200.0, damping: 2.5}

dynamics:
  repulsion: {stiffness: 5.0e3, restitution: 0.2}
  viscosity: {}
  binders: {}
  gravity: {g: [0, 0, -9.81]}
  face: {}
  cylinder: {}

controllers:
  - type: emitter           # clusters of 10 (three layers), 12 a second, from 0.7 m above the surface
    name: clusters
    material: water
    shape: tetrahedron
    layers: 3
    position: [0, 0, 1.3]
    direction: [0, 0, -1]
    speed: 1.5
    rate: 120
    start: 0.4
    stop: 1.5
  - type: sink              # the domain: nothing should leave it
    min: [-2, -2, -1]
    max: [2, 2, 3]
    remove: outside

output:
  every: 1
