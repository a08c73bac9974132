# The paper's Fig. 32: a terrain test on the multiple-scope backend, 4,500 fluid particles; its
# picture shows the surfaces of the fluid and of the terrain (here `fisxkit render --surface`,
# the terrain drawn as its faces). The terrain is MATLAB's peaks turned upside down (height
# -1.5 m): three basins, the deepest 1.5 m, and two hills 1.2 and 0.6 m high, over a plain,
# inside a tray. A slab of fluid is dropped over the hills; it runs off them and pools in the
# basins. The full run (2.5 s) takes 61 s on this project's 2 cores with one thread: they are
# shared with other work, and two threads, waiting on each other at every parallel region,
# took 351 s. On cores of your own, drop `threads: 1` to run the tiles in parallel.
scene:
  name: terrain-pools
  description: 4,500 fluid particles on multi-scope run off the hills of an inverted peaks terrain into its three basins.
  seed: 32

time:
  frames: 50
  frame_time: 0.05          # 2.5 s

integrator: {step: fixed, dt: 1.0e-3}

backend: {type: multi-scope, threads: 1}

materials:
  water: {radius: 0.04, density: 1000, viscosity: 0.2}
  ground: {radius: 0.03, density: 2500, viscosity: 0.2}

nodes:
  - name: terrain
    kind: terrain             # fixed: static faces
    material: ground
    function: peaks
    size: [4.0, 4.0, 0]
    height: -1.5              # upside down: peaks' peaks become basins
    spacing: 0.125            # 33 x 33 vertices, 2,048 faces
  - name: tray                # walls around the terrain up to z = 1.5 (its floor lies below the deepest basin)
    kind: tray
    material: ground
    size: [4.1, 4.1, 3.2]
    spacing: 0.41
    transform: {translate: [0, 0, -1.7]}
  - name: water
    kind: block
    material: water
    size: [2.4, 2.4, 0.4]     # 30 x 30 x 5 = 4,500 particles, over the hills and basins
    transform: {translate: [0, 0, 1.65]}
    jitter: 0.002

dynamics:
  repulsion: {stiffness: 2.0e4, restitution: 0.1}
  attraction: {range: 0.2, stiffness: 4.0, rest_density: 4.2}
  viscosity: {}
  gravity: {g: [0, 0, -9.81]}
  face: {}

output:
  every: 2
