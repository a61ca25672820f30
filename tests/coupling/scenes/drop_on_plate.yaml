# A sphere dropped onto a small cantilever plate (linear shell, clamped along x = 0), penalty contact
# (on the plate's top face, 1 mm above its mid-surface: the sphere starts 0.5 mm above it).
name: drop_on_plate
time: {dt: 1.0e-5, end: 3.0e-3}
output: {dir: out, every: 1.0e-4}
dem:
  domain: [[-0.05, -0.05, -0.1], [0.25, 0.15, 0.1]]
  gravity: [0.0, 0.0, 0.0]
  materials:
    steel_ball: {young: 2.0e11, poisson: 0.3, density: 7800.0}
  particles:
    - {material: steel_ball, radius: 0.005, position: [0.1437, 0.0431, 0.0065], velocity: [0.0, 0.0, -1.0]}
structures:
  - name: plate
    kind: shell
    model: linear
    material: {young: 7.0e10, poisson: 0.3, density: 2700.0}
    geometry: {kind: rectangle, origin: [0, 0, 0], u: [0.2, 0, 0], v: [0, 0.1, 0], divisions: [8, 4]}
    thickness: 0.002
    supports: [{box: [[-0.001, -0.001, -0.001], [0.001, 0.101, 0.001]], fix: all}]
contact:
  - {between: [steel_ball, plate], model: penalty, stiffness: 1.0e5}
coupling: {substeps: 10}
