# The paper's terrain flood (Fig. 34): about 9,000 fluid particles released over a terrain made
# from the MATLAB logo, the L-shaped membrane's first eigenmode, inside an open tray. The water
# falls on the hump, runs off it and fills the valleys: the notch of the L and the rim.
scene:
  name: flood
  description: 9,072 fluid particles flood an L-membrane terrain of 3,200 faces inside a tray.
  seed: 34

time:
  frames: 60
  frame_time: 0.05          # 3 s

integrator: {step: fixed, dt: 5.0e-4}

materials:
  water: {radius: 0.05, density: 1000, viscosity: 0.3}
  ground: {radius: 0.03, density: 2500, viscosity: 0.3}

nodes:
  - name: terrain
    kind: terrain             # fixed: its faces are static geometry
    material: ground
    function: l-membrane
    size: [4.0, 4.0, 0]
    height: 1.0
    spacing: 0.1              # 41 x 41 vertices, 3,200 faces
  - name: tray
    kind: tray
    material: ground
    size: [4.1, 4.1, 1.4]
    spacing: 0.2
    transform: {translate: [0, 0, -0.04]}
  - name: water
    kind: block
    material: water
    size: [3.6, 3.6, 0.7]     # 36 x 36 x 7 = 9,072 particles
    transform: {translate: [0, 0, 1.6]}
    jitter: 0.002

dynamics:
  repulsion: {stiffness: 2.0e4, restitution: 0.1}
  attraction: {range: 0.25, stiffness: 8.0, rest_density: 4.2}
  viscosity: {}
  gravity: {g: [0, 0, -9.81]}
  face: {}

output:
  every: 2
