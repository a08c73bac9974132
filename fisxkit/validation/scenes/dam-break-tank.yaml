# The dam-break case's template (fisxkit/validation/dam_break.py): an open tank of fixed faces
# 0.8 m long and 0.3 m high for a water column of width a = 0.1 m and height 2a standing against
# its left wall. The faces' vertices have radius 2 mm, so each wall sits 2 mm behind the surface
# the water meets: the floor at z = 0, the left wall at x = 0, the right wall at x = 0.8 m (8a:
# the front does not reach it within the run). The water is one layer of spheres in the plane
# y = 0, a 2-D flow: no force has a y component, exactly, so it stays there (a compressed single
# layer buckles out of its plane at the least push). The case adds the water node (positions,
# radii and masses of a settled column) and, while the column settles, a gate at x = a; it sets
# the repulsion's stiffness and restitution and the step for each resolution (the values below
# are the coarsest one's) and reports every value it uses. No viscosity and no attraction: the
# case's docstring says why.
scene:
  name: dam-break
  description: A water column of width a and height 2a collapses on a frictionless floor.
  seed: 1
time: {frames: 120, frame_time: 0.0025}
integrator: {method: semi-implicit-euler, step: fixed, dt: 1.68e-5}
backend: {type: single-scope, threads: 1}
materials:
  water: {radius: 0.00625, density: 1000}
  wall: {radius: 0.002, mass: 1.0}
nodes:
  # Each wall is one right triangle whose leg ab lies in the flow's plane y = 0 and whose leg ac
  # points along y: a particle at y = 0 meets the leg ab (its dot products with ac are exact
  # zeros), so the contact's closest point, and the force, have y = 0 exactly.
  - name: tank
    kind: particles
    material: wall
    fixed: true
    points: [
      [-0.01, 0, -0.002], [0.81, 0, -0.002], [-0.01, 0.0125, -0.002],     # floor, z = 0 for the water
      [-0.002, 0, -0.01], [-0.002, 0, 0.3], [-0.002, 0.0125, -0.01],      # left wall, x = 0
      [0.802, 0, -0.01], [0.802, 0, 0.3], [0.802, 0.0125, -0.01]]         # right wall, x = 0.8 m
    faces: [[0, 1, 2], [3, 4, 5], [6, 7, 8]]
dynamics:
  repulsion: {stiffness: 9810.0, restitution: 1.0, law: linear}
  gravity: {g: [0, 0, -9.81]}
  face: {}
