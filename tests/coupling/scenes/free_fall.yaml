# DEM only (no structure is built): one sphere thrown upwards under gravity.
# Velocity Verlet is exact for a constant force: z(t) = z0 + w0 t - g t^2 / 2.
name: free_fall
time: {dt: 1.0e-6, end: 0.01}
output: {dir: out, every: 0.001}
dem:
  domain: [[-1, -1, -1], [1, 1, 1]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    glass: {young: 6.0e10, poisson: 0.25, density: 2500.0}
  particles:
    - {material: glass, radius: 0.005, position: [0.0, 0.0, 0.0], velocity: [0.5, 0.0, 2.0]}
