# The paper's waterfall (Fig. 16): a 4 x 4 emitter pours water onto a ledge of faces; it runs
# off the edge and falls into a tray, where a drain removes it, so the run reaches a steady
# state (the count levels off). In the paper the emitter was MATLAB code between engine calls;
# here it is a controller declared below.
scene:
  name: waterfall
  description: A 4 x 4 emitter pours water over a ledge of faces into a tray with a drain.
  seed: 16

time:
  frames: 80
  frame_time: 0.05          # 4 s

integrator: {step: fixed, dt: 5.0e-4}

materials:
  water: {radius: 0.03, density: 1000, viscosity: 0.05}
  rock: {radius: 0.02, density: 2500, viscosity: 0.05}

nodes:
  - name: ledge             # a closed box of faces, top at z = 0.9, front edge at x = 0.1
    kind: box
    material: rock
    fixed: true
    size: [1.2, 0.6, 0.2]
    spacing: 0.08
    transform: {translate: [-0.5, 0, 0.8]}
  - name: tray              # the ledge stands in it; what splashes over its rim is removed below
    kind: tray
    material: rock
    fixed: true
    size: [3.0, 1.2, 0.3]
    spacing: 0.1

dynamics:
  repulsion: {stiffness: 5.0e3, restitution: 0.2}
  viscosity: {}
  gravity: {g: [0, 0, -9.81]}
  face: {}

controllers:
  - type: emitter           # 16 particles a shot, a shot every spacing travelled: 400 particles/s
    name: spout
    material: water
    shape: rectangle
    nx: 4
    ny: 4
    position: [-0.9, 0, 1.1]
    direction: [1, 0, -0.3]
    speed: 1.5
    stop: 3.0
  - type: sink              # the drain: a kill volume on the tray floor at the far end
    min: [1.2, -0.6, -0.1]
    max: [1.5, 0.6, 0.15]
  - type: sink              # the domain: anything that escapes the tray is removed
    min: [-1.6, -0.7, -0.2]
    max: [1.6, 0.7, 2.0]
    remove: outside

output:
  every: 2
