# The paper's Fig. 26, a viscosity test: a 5 x 5 emitter pours 2,500 particles of a viscous
# fluid (5 N s/m) into a tray of faces, where it spreads over the floor and piles up into a
# mound: after 6 s the highest fluid centre within 5 cm of the nozzle's axis is at 0.20 m,
# within 5 cm of the walls at 0.13 m. A thin fluid (viscosity 0.1) poured the same way
# splashes and runs out faster: after 0.8 s the median distance of the fluid on the floor
# from the nozzle's axis is 0.27 m against 0.20 m (tests/test_gallery_structures.py runs
# both). Nothing leaves the tray.
# Full run (120 frames, 6 s): 20 s of steps on 2 cores.
scene:
  name: viscous-tray
  description: A 5 x 5 emitter pours 2,500 particles of a viscous fluid into a tray, a viscosity test.
  seed: 26

time:
  frames: 120
  frame_time: 0.05          # 6 s

integrator: {step: fixed, dt: 5.0e-4}

materials:
  fluid: {radius: 0.02, density: 1000, viscosity: 5.0}
  wall: {radius: 0.01, density: 2500, viscosity: 2.0}

nodes:
  - {name: tray, kind: tray, material: wall, size: [1.0, 1.0, 0.2], spacing: 0.05}

dynamics:
  repulsion: {stiffness: 5.0e3, restitution: 0.2}
  viscosity: {}
  gravity: {g: [0, 0, -9.81]}
  face: {}

controllers:
  - type: emitter           # 25 particles a shot, a shot every 4 cm travelled: 625 particles/s for 4 s
    name: nozzle
    material: fluid
    shape: rectangle
    nx: 5
    ny: 5
    position: [0, 0, 0.45]
    direction: [0, 0, -1]
    speed: 1.0
    max_particles: 2500

output:
  every: 1
