# Free fall and bounce on a face: a ball dropped from 0.5 m onto a fixed square of two faces.
# The accuracy report's contact case: free flight is easy, the bounce is stiff.
scene:
  name: bounce
  description: A ball falls 0.5 m onto a fixed floor of two faces and bounces (restitution 0.8).

time: {frames: 20, frame_time: 0.05}

integrator: {step: fixed, dt: 4.0e-4}

materials:
  ball: {radius: 0.05, mass: 0.2}
  floor: {radius: 0.01, mass: 1.0}

nodes:
  - name: floor
    kind: particles
    material: floor
    fixed: true
    points: [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
    faces: [[0, 1, 2], [0, 2, 3]]
  - name: ball
    kind: particles
    material: ball
    points: [[0.1, 0.2, 0.5]]

dynamics:
  repulsion: {stiffness: 2.0e4, restitution: 0.8}
  gravity: {g: [0, 0, -9.81]}
  face: {}
