# DEM only: a stream of glass spheres from a square face falls onto an outlet box at the bottom.
# Used by the inflow/outflow tests (tests/flows).
name: inflow
time: {dt: 2.0e-5, end: 0.02}
output: {dir: out, every: 1.0e-3}
dem:
  domain: [[-0.03, -0.03, 0.0], [0.03, 0.03, 0.1]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    glass: {young: 1.0e7, poisson: 0.25, density: 2500.0, restitution: 0.5, friction: 0.3}
  inlets:
    - region: {rectangle: {center: [0.0, 0.0, 0.09], size: [0.04, 0.04], normal: [0.0, 0.0, -1.0]}}
      material: glass
      radius: 0.002
      rate: 2000
      velocity: [0.0, 0.0, -2.0]
      seed: 7
  outlets:
    - box: [[-0.03, -0.03, 0.0], [0.03, 0.03, 0.04]]
