# The paper's Fig. 25, the first use of shadow particles for faces: 200 particles (a 5 x 5 x 8
# block) fall into a funnel of faces and pour through its neck into a tray. Every push of the
# funnel on a particle is a shadow particle at the closest point of a face (render with
# `fisxkit render out/funnel-shadows --shadows` to see them in blue). Full run (40 frames,
# 2 s): 5 s on 2 cores.
scene:
  name: funnel-shadows
  description: About 200 particles pour through a funnel of faces, meeting it through shadow particles.
  seed: 25

time:
  frames: 40
  frame_time: 0.05          # 2 s

integrator: {step: fixed, dt: 5.0e-4}

materials:
  water: {radius: 0.02, density: 1000, viscosity: 0.1}
  glass: {radius: 0.02, density: 2500, viscosity: 0.1}   # a wall 2 cm thick: its shadows show

nodes:
  - name: funnel            # neck radius 10 cm (6 cm free for a particle's centre), mouth 30 cm, 30 cm tall
    kind: funnel
    material: glass
    bottom_radius: 0.1
    top_radius: 0.3
    height: 0.3
    spacing: 0.04
    transform: {translate: [0, 0, 0.35]}
  - {name: tray, kind: tray, material: glass, size: [0.8, 0.8, 0.15], spacing: 0.1}
  - name: water             # 5 x 5 x 8 particles at spacing 0.04, lowest layer 16 cm above the mouth
    kind: block
    material: water
    size: [0.2, 0.2, 0.32]
    transform: {translate: [0, 0, 0.95]}

dynamics:
  repulsion: {stiffness: 5.0e3, restitution: 0.2}
  viscosity: {}
  gravity: {g: [0, 0, -9.81]}
  face: {}

output:
  every: 1
