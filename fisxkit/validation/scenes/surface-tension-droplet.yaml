# The surface-tension case's template (fisxkit/validation/surface_tension.py): about 2,000 fluid
# particles (radius 0.05 m, density 1000 kg/m^3) cut as a sphere from a face-centred cubic
# lattice whose spacing (0.12283 m) makes the pseudo-density of an interior particle equal the
# rest density 4.2 at the range 0.25 m, jittered by a tenth of the spacing, in zero gravity.
# The case relaxes it (viscosity 0.4 N s/m), then stretches it into a mode-2 ellipsoid and
# records its shape with the viscosity set to zero; it changes the particle count, the
# attraction's parameters and the lattice spacing per setting.
scene:
  name: surface-tension-droplet
  description: A free droplet in zero gravity, relaxed, then stretched into mode 2 to oscillate.
  seed: 1
time: {frames: 100, frame_time: 0.04}
integrator: {method: semi-implicit-euler, step: fixed, dt: 0.004}
backend: {type: single-scope, threads: 1}
materials:
  fluid: {radius: 0.05, density: 1000, viscosity: 0.4}
nodes:
  - name: droplet
    kind: block
    shape: sphere
    packing: hex
    material: fluid
    spacing: 0.12283
    size: [1.7106, 1.7106, 1.7106]
    jitter: 0.012283
dynamics:
  repulsion: {stiffness: 2000.0, restitution: 0.5}
  attraction: {range: 0.25, stiffness: 8.0, rest_density: 4.2}
  viscosity: {}
