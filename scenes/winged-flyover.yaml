# The paper's Fig. 17: the winged model's flyover, propelled by a particle-dependent vectored
# impulse. The thrust (2 N along the nose, `frame: body`, so it turns with the model) is shared
# among the particles by a thrust map, the `temperature` field (`distribute: temperature`):
# 1 on the body and fin, 0.65 on the left wing, 1.35 on the right. The map is held per wing by
# hold-temperature on the wings' particle ids (the winged generator's order: body rings 0-103,
# left wing 104-135 with its root row, right wing 136-159, fin 160-168); thermal's conductance
# is 0, so the field never flows and is only the map. The stronger right wing swings the nose
# left (+y): a constant yaw torque, so the turn tightens. Lift (a world-frame impulse of the
# model's weight, 169 x 0.01 kg x 9.81 m/s^2, shared by mass) holds it level above the hills.
# There is no air: the path bends less than the nose turns.
# Full run (60 frames, 3 s): 68 s on two cores shared with other work.
scene:
  name: winged-flyover
  description: A winged model flies over hills on a thrust map that gives its right wing more thrust, so it turns left.
  seed: 17

time:
  frames: 60
  frame_time: 0.05          # 3 s

integrator: {method: velocity-verlet, step: fixed, dt: 2.0e-4}
backend: {skin: 1.0}        # wide lists: the model moves fast against its 3 mm radius

materials:
  hull: {radius: 0.003, mass: 0.01}
  ground: {radius: 0.02, density: 2500}

nodes:
  - name: pegasus           # 169 particles, 284 faces, 10,833 binders
    kind: winged
    material: hull
    length: 1.0
    spacing: 0.08
    transform: {translate: [-4.5, -1.5, 1.6]}
    velocity: [1.5, 0, 0]
    temperature: 1.0        # the thrust map's value on the body and fin
    binders: {connect: within, distance: 0.6, stiffness: 500.0, damping: 0.2}
  - name: hills             # fixed faces below the flight: 345 vertices, 616 faces
    kind: terrain
    material: ground
    function: peaks
    size: [11.0, 7.0, 0]
    height: 0.8
    spacing: 0.5

dynamics:
  repulsion: {stiffness: 1.0e4, restitution: 0.5}
  binders: {}
  thermal: {conductance: 0.0}   # brings the temperature field; nothing flows
  gravity: {g: [0, 0, -9.81]}
  face: {}

controllers:
  - type: hold-temperature  # the left wing (+y) outside the body: 0.65 of the body's share
    ids: [105, 106, 107, 109, 110, 111, 113, 114, 115, 117, 118, 119,
          121, 122, 123, 125, 126, 127, 129, 130, 131, 133, 134, 135]
    temperature: 0.65
  - type: hold-temperature  # the right wing (-y): 1.35
    ids: [136, 137, 138, 139, 140, 141, 142, 143, 144, 145, 146, 147,
          148, 149, 150, 151, 152, 153, 154, 155, 156, 157, 158, 159]
    temperature: 1.35
  - type: impulse           # propulsion: 2 N along the nose, shared by the map
    nodes: [/pegasus]
    frame: body
    direction: [1, 0, 0]
    force: 2.0
    distribute: temperature   # the thrust map
  - type: impulse           # lift: the model's weight, 1.69 kg x 9.81 m/s^2, shared by mass
    nodes: [/pegasus]
    direction: [0, 0, 1]
    force: 16.5789
