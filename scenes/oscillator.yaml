# The two-body binder oscillator: the analytic yardstick of the accuracy report
# (`fisxkit report accuracy scenes/oscillator.yaml`). Period 2 pi sqrt(mu / k) = 0.513 s.
scene:
  name: oscillator
  description: Two particles (1 kg and 2 kg) joined by an undamped binder, released stretched by 0.2 m.

time: {frames: 10, frame_time: 0.1}

integrator: {step: fixed, dt: 2.0e-3}

materials:
  m: {radius: 0.1, mass: 1.0}

nodes:
  - name: pair
    kind: particles
    material: m
    points: [[0, 0, 0], [1.0, 0, 0]]
    masses: [1.0, 2.0]
    binders: {connect: pairs, pairs: [[0, 1]], rest: 0.8, stiffness: 100.0, damping: 0.0}

dynamics:
  binders: {}

reference: {solution: harmonic-pair}   # the report compares with the exact solution
