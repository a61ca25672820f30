# DEM only: two packs of 20 glass spheres with friction thrown at each other and onto a floor
# (pair and wall contact histories matter). Used by the checkpoint/restart tests.
name: pile
time: {dt: 2.0e-6, end: 8.8e-4}   # 440 steps; pair and floor contacts at step 220
output: {dir: out, every: 8.0e-5}
dem:
  domain: [[-0.03, -0.03, 0.0], [0.03, 0.03, 0.06]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    glass: {young: 1.0e8, poisson: 0.25, density: 2500.0, restitution: 0.6, friction: 0.5}
  particles:
    - material: glass
      radius: 0.002
      count: 20
      region: {box: [[-0.0171, -0.01, 0.0006], [-0.0001, 0.01, 0.02]]}
      velocity: [2.0, 0.1, -1.0]
      seed: 3
      arrangement: lattice   # the contact timing above depends on it
    - material: glass
      radius: 0.002
      count: 20
      region: {box: [[0.0001, -0.01, 0.0006], [0.0171, 0.01, 0.02]]}
      velocity: [-2.0, 0.0, -1.0]
      seed: 4
      arrangement: lattice
  walls:
    - {plane: true, point: [0.0, 0.0, 0.0005], normal: [0.0, 0.0, 1.0], material: glass}
