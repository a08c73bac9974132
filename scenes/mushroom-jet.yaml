# The paper's Fig. 33: a fluid jet mushrooming under gravity, 3,200 particles, on the
# multiple-scope backend (its picture is the extracted fluid surface: `fisxkit render
# --surface`). An 8 x 8 nozzle on the floor of a tray shoots water upward, each shot turned by
# a random angle about the axis (a round stem), faster and faster (3.5 to 5 m/s over 0.7 s).
# The head slows under gravity while the stem behind it still rises, so the arriving fluid
# spreads sideways into a cap twice as wide as the stem; when the nozzle stops (0.7 s, 3,200
# particles) the cap falls as an umbrella around the stem. The full run (1.5 s) takes 22 s on
# this project's 2 cores with one thread (two threads, on cores shared with other work, were
# more than 5 times slower; on cores of your own, drop `threads: 1`).
scene:
  name: mushroom-jet
  description: A water jet shot upward on multi-scope mushrooms under gravity into a cap wider than its stem.
  seed: 33

time:
  frames: 30
  frame_time: 0.05          # 1.5 s

integrator: {step: fixed, dt: 5.0e-4}

backend: {type: multi-scope, threads: 1}

materials:
  water: {radius: 0.025, density: 1000, viscosity: 0.05}
  ground: {radius: 0.02, density: 2500, viscosity: 0.05}

nodes:
  - name: floor
    kind: tray
    material: ground
    size: [3.0, 3.0, 0.3]
    spacing: 0.25

dynamics:
  repulsion: {stiffness: 1.0e4, restitution: 0.1}
  attraction: {range: 0.125, stiffness: 1.0, rest_density: 4.2}
  viscosity: {}
  gravity: {g: [0, 0, -9.81]}
  face: {}

controllers:
  - type: emitter           # 64 particles a shot, 70 shots a second: 50 shots in 0.7 s
    name: jet
    material: water
    shape: rectangle
    nx: 8
    ny: 8
    randomise: true
    position: [0, 0, 0.1]
    direction: [0, 0, 1]
    speed: {keyframes: [[0, 3.5], [0.7, 5.0]]}
    rate: 4480              # shots one spacing apart at the slowest speed
    max_particles: 3200

output:
  every: 1
