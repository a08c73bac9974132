# A slab of fluid in zero gravity pulls itself into a round droplet: attraction (pseudo-density
# relaxation) gives cohesion, viscosity damps the wobble, repulsion keeps particles apart.
scene:
  name: droplet
  description: A 16 x 8 x 8 block of fluid particles in zero gravity settles into a droplet.
  seed: 3

time:
  frames: 160
  frame_time: 0.05          # 8 s in all

integrator: {step: fixed, dt: 1.0e-3}

materials:
  water: {radius: 0.05, density: 1000, viscosity: 0.4}   # viscosity: N s/m at contact

nodes:
  - name: slab
    kind: block
    material: water
    size: [1.6, 0.8, 0.8]     # 16 x 8 x 8 = 1,024 particles at spacing 0.1
    jitter: 0.002

dynamics:
  repulsion: {stiffness: 2.0e3, restitution: 0.5}
  # rest density below the packed lattice's (5.7): the slab first loosens, then surface tension rounds it
  attraction: {range: 0.25, stiffness: 8.0, rest_density: 4.2}
  viscosity: {}
