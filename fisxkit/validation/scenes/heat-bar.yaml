# The heat case's template (fisxkit/validation/heat.py): a bar of 80 x 4 x 4 particles on a cubic
# lattice (spacing 0.11 m, radius 0.05 m, so the thermal reach 2 (r_A + r_B) = 0.2 m is 1.82
# spacings: the 26 neighbours of the first three shells). No force acts (no repulsion, no
# gravity): the particles stay on their lattice and only heat moves. The case sets the half
# x < 0 to 400 K before the first step (two half-spaces; or holds it there with
# hold-temperature for the semi-infinite bar) and changes conductance, heat capacity, spacing
# and packing per setting; the step is 1/20 of c / (g x neighbours), and the frame time is set
# from the predicted diffusivity.
scene:
  name: heat-bar
  description: One-dimensional conduction in a bar of particles, the half x < 0 hot.
time: {frames: 16, frame_time: 0.25}
integrator: {method: semi-implicit-euler, step: fixed, dt: 0.0019}
backend: {type: single-scope, threads: 1}
materials:
  bar: {radius: 0.05, density: 1000, heat_capacity: 1.0, conductance: 1.0}   # J/K, W/K per particle
nodes:
  - name: bar
    kind: block
    material: bar
    packing: cubic
    spacing: 0.11
    size: [8.8, 0.44, 0.44]       # 80 x 4 x 4 particles
    temperature: 300.0
dynamics:
  thermal: {hold_fixed: true}
