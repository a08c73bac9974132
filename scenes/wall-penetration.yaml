# The paper's Fig. 35: thermal wall penetration with 4,200 particles, whose temperature sets
# their viscosity (proximity-controlled thermal couplings; as a particle heats up its viscosity
# drops). A jet of hot melt (2,016 particles at 500 K) strikes a wall of 2,184 free wax
# particles at 280 K, face-centred packed, that rests against a fixed plate of faces with a
# 0.6 m square hole behind the jet. Nothing but viscosity holds the wall together: 500 N s/m
# while cold, falling to 0.3 N s/m between 330 and 350 K (temperature-viscosity). The wall
# holds while the jet heats it; once the wax in front of the hole has passed the transition the
# jet pushes it through and follows it. With the heat exchange off the wall stays cold and
# holds (tests/test_gallery_fluids.py). Zero gravity: a free wall under gravity would slump,
# since viscosity slows flow but bears no load. The full run (2 s) takes 17 s on this project's
# 2 cores.
scene:
  name: wall-penetration
  description: A hot jet melts its way through a wall of free particles that viscosity holds together while cold.
  seed: 35

time:
  frames: 50
  frame_time: 0.04          # 2 s

integrator: {step: fixed, dt: 4.0e-4}

materials:
  melt: {radius: 0.05, density: 1000, viscosity: 0.2, heat_capacity: 2.0, conductance: 4.0}
  wax: {radius: 0.05, density: 2000, heat_capacity: 0.5, conductance: 0.25}
  rock: {radius: 0.05, density: 4000, viscosity: 0.2, conductance: 0.0}

nodes:
  - name: wall              # 4 x 42 x 26 planes of a face-centred lattice: 2,184 particles
    kind: block
    material: wax
    packing: hex
    size: [0.3, 2.9, 1.8]
    transform: {translate: [0.5, 0, 0]}
    temperature: 280.0
  - name: backplate         # fixed faces touching the wall's back, a 0.6 m square hole on the jet's axis
    kind: particles
    material: rock
    fixed: true
    points: [[0.706, -1.5, -0.95], [0.706, 1.5, -0.95], [0.706, 1.5, 0.95], [0.706, -1.5, 0.95],
             [0.706, -0.3, -0.3], [0.706, 0.3, -0.3], [0.706, 0.3, 0.3], [0.706, -0.3, 0.3]]
    faces: [[0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]]

dynamics:
  repulsion: {stiffness: 2.0e4, restitution: 0.2}
  viscosity: {}
  thermal: {}
  face: {}

controllers:
  - type: emitter           # 36 particles a shot, a shot every 1/30 s: 56 shots in 1.87 s
    name: jet
    material: melt
    shape: rectangle
    nx: 6
    ny: 6
    position: [-0.1, 0, 0]
    direction: [1, 0, 0]
    speed: 3.0
    temperature: 500.0
    max_particles: 2016
  - type: temperature-viscosity   # the wax only; the melt keeps 0.2 N s/m
    materials: [wax]
    table: [[280, 500.0], [330, 500.0], [350, 0.3], [500, 0.2]]   # K -> N s/m
  - type: sink              # the domain: spray that flies off is removed
    min: [-1.5, -2.0, -2.0]
    max: [2.5, 2.0, 2.0]
    remove: outside

output:
  every: 2
