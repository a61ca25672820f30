# A tungsten ball (3.77 kg) released at rest on the tip of a light steel cantilever (0.123 kg): a
# mass ratio of 30.6, where plain staggering is unstable and Aitken needs many iterations.
name: heavy_on_cantilever
time: {dt: 1.0e-4, end: 0.07}
output: {dir: out, every: 1.0e-4, paraview: false}
dem:
  domain: [[-0.1, -0.1, -0.1], [0.35, 0.1, 0.15]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    tungsten: {young: 4.0e11, poisson: 0.28, density: 19300.0}
  particles:
    - {material: tungsten, radius: 0.036, position: [0.2, 0.0, 0.041], velocity: [0.0, 0.0, 0.0]}
structures:
  - name: rod
    kind: beam
    material: {young: 2.1e11, poisson: 0.3, density: 7850.0}
    geometry: {start: [0.0, 0.0, 0.0], end: [0.2, 0.0, 0.0]}
    section: {shape: circle, radius: 0.005}
    elements: {count: 10, nodes: 3}
    supports: [{at: start, fix: all}]
    gravity: false
contact:
  - {between: [tungsten, rod], model: penalty, stiffness: 1.0e7, damping: 0.0}
coupling: {iterations: 50, tolerance: 1.0e-8, relaxation: iqn-ils}
