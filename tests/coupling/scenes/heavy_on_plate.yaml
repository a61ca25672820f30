# A tungsten ball (2.18 kg) thrown at 1 m/s onto the centre of a thin clamped steel plate
# (0.2 m x 0.2 m x 1 mm, 0.312 kg): a mass ratio of 7, a rockfall on a light panel.
name: heavy_on_plate
time: {dt: 1.0e-4, end: 0.03}
output: {dir: out, every: 5.0e-4, paraview: false}
dem:
  domain: [[-0.05, -0.05, -0.1], [0.25, 0.25, 0.12]]
  gravity: [0.0, 0.0, 0.0]
  materials:
    tungsten: {young: 4.0e11, poisson: 0.28, density: 19300.0}
  particles:
    - {material: tungsten, radius: 0.03, position: [0.1, 0.1, 0.031], velocity: [0.0, 0.0, -1.0]}
structures:
  - name: plate
    kind: shell
    model: linear
    material: {young: 2.1e11, poisson: 0.3, density: 7800.0}
    geometry: {kind: rectangle, origin: [0, 0, 0], u: [0.2, 0, 0], v: [0, 0.2, 0], divisions: [8, 8]}
    thickness: 0.001
    supports:
      - {box: [[-0.001, -0.001, -0.001], [0.001, 0.201, 0.001]], fix: all}
      - {box: [[0.199, -0.001, -0.001], [0.201, 0.201, 0.001]], fix: all}
      - {box: [[-0.001, -0.001, -0.001], [0.201, 0.001, 0.001]], fix: all}
      - {box: [[-0.001, 0.199, -0.001], [0.201, 0.201, 0.001]], fix: all}
contact:
  - {between: [tungsten, plate], model: penalty, stiffness: 1.0e6, damping: 0.0}
coupling: {iterations: 50, tolerance: 1.0e-8, relaxation: iqn-ils}
