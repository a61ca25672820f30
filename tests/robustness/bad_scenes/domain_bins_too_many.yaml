# A 20 m box for 2 mm grains: LIGGGHTS would need 6.7e3^3 = 3e11 neighbour bins and abort the process ("Too many neighbor bins")
# expect: dem.domain: given a domain of 20 x 20 x 20 m for a neighbour cutoff of 0.006 m
name: bins
time: {dt: 2.0e-6, end: 2.0e-5}
output: {dir: out, every: 1.0e-5}
dem:
  domain: [[-10.0, -10.0, 0.0], [10.0, 10.0, 20.0]]
  materials:
    glass: {young: 1.0e8, poisson: 0.25, density: 2500.0, restitution: 0.6, friction: 0.5}
  particles:
    - {material: glass, radius: 0.002, position: [0.0, 0.0, 1.0]}
