# A hot jet of fluid hits a cold wall of fixed particles. Heat flows from the fluid into the
# wall (the wall particles warm up: hold_fixed is off), and the fluid thickens as it cools:
# the temperature-viscosity controller maps temperature to viscosity (the paper's Fig. 35).
scene:
  name: hot-jet
  description: A jet of hot fluid strikes a cold fixed wall; heat spreads into the wall and the fluid thickens.
  seed: 8

time:
  frames: 75
  frame_time: 0.02          # 1.5 s

integrator: {step: fixed, dt: 2.0e-4}

materials:
  melt: {radius: 0.05, density: 1000, viscosity: 0.2, heat_capacity: 1.0, conductance: 0.5}
  wall: {radius: 0.05, density: 2500, viscosity: 0.2, heat_capacity: 3.0, conductance: 2.0}

nodes:
  - name: wall
    kind: block
    material: wall
    fixed: true
    size: [0.3, 1.6, 1.2]       # 3 x 16 x 12 particles
    transform: {translate: [1.0, 0, 0.65]}
    temperature: 280.0
  - name: floor
    kind: bed
    material: wall
    size: [3.0, 2.6, 0.1]
    transform: {translate: [-0.4, 0, 0]}
    temperature: 280.0
  - name: jet
    kind: block
    material: melt
    shape: cylinder
    size: [0.5, 0.5, 1.0]       # a round slug along z, turned to fly along x
    transform: {translate: [0.0, 0, 0.7], rotate: [0, 90, 0]}
    velocity: [3.0, 0, 0]
    temperature: 420.0

dynamics:
  repulsion: {stiffness: 2.0e4, restitution: 0.2}
  attraction: {range: 0.25, stiffness: 6.0, rest_density: 4.2}
  viscosity: {}
  thermal: {hold_fixed: false}
  gravity: {g: [0, 0, -9.81]}

controllers:
  - type: temperature-viscosity
    materials: [melt]
    table: [[280, 3.0], [320, 1.5], [380, 0.4], [420, 0.2]]   # K -> N s/m: hot thins, cold thickens
