# DEM only: 4000 Hertz grains (Young 5 MPa, r = 1 mm) fall onto a plane and settle; nothing to
# couple. 10 000 steps of 2e-5 s (16 % of the grains' Rayleigh time), 20 frames. Used by
# `gipsy bench` (gipsy run against a plain LIGGGHTS script of the same input) and tools/bench-check.
name: grains_fall
time: {dt: 2.0e-5, end: 0.2}
output: {dir: results/grains_fall, every: 0.01}
dem:
  engine: liggghts
  domain: [[-0.035, -0.035, 0.0], [0.035, 0.035, 0.07]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    grain: {young: 5.0e6, poisson: 0.3, density: 2500.0, restitution: 0.5, friction: 0.3}
  particles:
    - material: grain
      radius: 1.0e-3
      count: 4000
      region: {box: [[-0.03, -0.03, 0.004], [0.03, 0.03, 0.066]]}
      seed: 7
      arrangement: lattice
  walls:
    - {plane: true, point: [0.0, 0.0, 0.002], normal: [0.0, 0.0, 1.0], material: grain}
