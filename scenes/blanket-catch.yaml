# The paper's Fig. 1, flow catching: a stream falls on a blanket of interlinked cylinders,
# particles and faces (a blanket node of 17 x 9 particles, 256 faces and 408 cylinders, a
# binder on every edge). The blanket hangs in a frame tilted 10 degrees: its two long edges and
# its upper end lie inside fixed rails, closed boxes of faces that hold them (the long edges may
# slide along their rails), and its lower end is open. The stream (a 3 x 3 emitter from 0.4 to
# 1.2 s) sags the blanket into a pocket that holds the water; when the stream stops, the blanket
# springs back, tips the water over its open end into the drain below, and returns to its
# unloaded shape. Full run (70 frames, 3.5 s): 13 s on 2 cores.
scene:
  name: blanket-catch
  description: A stream caught by a blanket of cylinders, particles and faces, which sags, holds it and springs back.
  seed: 1

time:
  frames: 70
  frame_time: 0.05          # 3.5 s

integrator: {step: fixed, dt: 5.0e-4}

materials:
  water: {radius: 0.03, density: 1000, viscosity: 0.5}
  cloth: {radius: 0.01, mass: 0.01, viscosity: 0.5}
  steel: {radius: 0.005, density: 7800, viscosity: 0.5}

nodes:
  - name: rig               # the frame and the blanket, centred at z = 0.8, lower end at +x
    kind: group
    transform: {translate: [0, 0, 0.8], rotate: [0, 10, 0]}
    children:
      # each rail is 4 cm square: an edge particle inside it is held 5 mm from its walls
      - {name: rail-head, kind: box, material: steel, size: [0.04, 0.64, 0.04], spacing: 0.32,
         transform: {translate: [-0.6, 0, 0]}}
      - {name: rail-south, kind: box, material: steel, size: [1.37, 0.04, 0.04], spacing: 0.274,
         transform: {translate: [0.065, -0.3, 0]}}
      - {name: rail-north, kind: box, material: steel, size: [1.37, 0.04, 0.04], spacing: 0.274,
         transform: {translate: [0.065, 0.3, 0]}}
      - name: blanket
        kind: blanket
        material: cloth
        size: [1.2, 0.6, 0]
        spacing: 0.075
        binders: {connect: edges, stiffness: 200.0, damping: 2.5}

dynamics:
  repulsion: {stiffness: 2.0e4, restitution: 0.2}   # stiff enough that the rails hold the loaded edges within 4 mm
  viscosity: {}
  binders: {}
  gravity: {g: [0, 0, -9.81]}
  face: {}                  # the water meets the blanket's faces and the rails
  cylinder: {}              # and the blanket's cylinders

controllers:
  - type: emitter           # 9 particles a shot, a shot every 4 cm travelled: 225 particles/s
    name: stream
    material: water
    nx: 3
    ny: 3
    position: [-0.35, 0, 1.3]
    direction: [0, 0, -1]
    speed: 1.5
    start: 0.4
    stop: 1.2
  - type: sink              # the drain: whatever falls past the blanket's open end
    min: [-2, -2, -1]
    max: [2, 2, 0.2]

output:
  every: 1
