# The paper's substrate deposition (Fig. 36): a circular emitter, turned by a random angle about
# its axis at every shot, sprays hot melt onto a cold substrate. Heat flows into the substrate
# (held at 300 K), and as the melt cools its viscosity rises (temperature-viscosity), so it
# spreads less and piles up.
scene:
  name: substrate
  description: A randomised circular emitter deposits hot melt that cools and thickens on a cold substrate.
  seed: 36

time:
  frames: 60
  frame_time: 0.05          # 3 s

integrator: {step: fixed, dt: 5.0e-4}

materials:
  melt: {radius: 0.02, density: 2000, viscosity: 0.02, heat_capacity: 1.0, conductance: 2.0}
  plate: {radius: 0.02, density: 8000, viscosity: 5.0, heat_capacity: 50.0, conductance: 4.0}   # sticky

nodes:
  - name: substrate         # a shallow dish of faces (8 cm deep at the corners), 26 x 26 vertices;
    kind: terrain           # viscosity is radial (no friction), so a flat plate would shed the melt
    material: plate
    function: bowl
    height: 0.04
    size: [1.0, 1.0, 0]
    spacing: 0.04
    temperature: 300.0

dynamics:
  repulsion: {stiffness: 5.0e3, restitution: 0.2}
  viscosity: {}
  thermal: {hold_fixed: false}
  gravity: {g: [0, 0, -9.81]}
  face: {}

controllers:
  - type: emitter           # 19 particles a shot (a disc of radius 2.5 spacings), 285 particles/s
    name: nozzle
    material: melt
    shape: circle
    nozzle_radius: 0.1
    position: [0, 0, 0.15]
    direction: [0, 0, -1]
    speed: 0.6
    spread: 4
    temperature: 700.0
    stop: 2.0
  - type: sink              # the domain: melt that runs off the plate is removed
    min: [-0.6, -0.6, -0.2]
    max: [0.6, 0.6, 1.0]      # (a splash that leaves the dish)
    remove: outside
  - type: hold-temperature  # the cold substrate: a heat sink at 300 K
    nodes: [/substrate]
    temperature: 300.0
  - type: temperature-viscosity
    materials: [melt]
    table: [[300, 5.0], [400, 1.0], [550, 0.1], [700, 0.02]]   # K -> N s/m

output:
  every: 2
