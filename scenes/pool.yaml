# Fluid pooling in a basin of fixed particles: a block of cohesive, viscous fluid falls into a
# bowl made of a fixed bed and four fixed walls, splashes, and settles into a pool.
scene:
  name: pool
  description: A block of fluid falls into a basin of fixed particles and pools at its bottom.
  seed: 4

time:
  frames: 100
  frame_time: 0.02          # 2 s

integrator: {step: fixed, dt: 5.0e-4}

materials:
  water: {radius: 0.05, density: 1000, viscosity: 0.3}
  stone: {radius: 0.05, density: 2500, viscosity: 0.3}

nodes:
  - name: basin
    kind: group
    children:
      - {name: bed, kind: bed, material: stone, size: [1.4, 1.4, 0.1], packing: hex}
      - {name: north, kind: block, material: stone, fixed: true, size: [1.4, 0.1, 0.4],
         transform: {translate: [0, 0.7, 0.2]}}
      - {name: south, kind: block, material: stone, fixed: true, size: [1.4, 0.1, 0.4],
         transform: {translate: [0, -0.7, 0.2]}}
      - {name: east, kind: block, material: stone, fixed: true, size: [0.1, 1.3, 0.4],
         transform: {translate: [0.7, 0, 0.2]}}
      - {name: west, kind: block, material: stone, fixed: true, size: [0.1, 1.3, 0.4],
         transform: {translate: [-0.7, 0, 0.2]}}
  - name: water
    kind: block
    material: water
    size: [0.6, 0.6, 0.8]       # 6 x 6 x 8 = 288 particles
    transform: {translate: [0.2, -0.1, 0.9]}

dynamics:
  repulsion: {stiffness: 4.0e3, restitution: 0.2}
  attraction: {range: 0.25, stiffness: 8.0, rest_density: 4.2}
  viscosity: {}
  gravity: {g: [0, 0, -9.81]}
