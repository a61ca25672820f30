# a pack radius tiny against its region (an int64 overflow when its lattice was sampled)
# expect: dem.particles[0].radius: given 1e-30 m in a region
name: pile
time:
  dt: 2.0e-06
  end: 0.00088
output:
  dir: out
  every: 8.0e-05
dem:
  domain:
  - - -0.03
    - -0.03
    - 0.0
  - - 0.03
    - 0.03
    - 0.06
  gravity:
  - 0.0
  - 0.0
  - -9.81
  materials:
    glass:
      young: 1.0e8
      poisson: 0.25
      density: 2500.0
      restitution: 0.6
      friction: 0.5
  particles:
  - material: glass
    radius: 1.0e-30
    count: 20
    region:
      box:
      - - -0.0171
        - -0.01
        - 0.0006
      - - -0.0001
        - 0.01
        - 0.02
    velocity:
    - 2.0
    - 0.1
    - -1.0
    seed: 3
  - material: glass
    radius: 0.002
    count: 20
    region:
      box:
      - - 0.0001
        - -0.01
        - 0.0006
      - - 0.0171
        - 0.01
        - 0.02
    velocity:
    - -2.0
    - 0.0
    - -1.0
    seed: 4
  walls:
  - plane: true
    point:
    - 0.0
    - 0.0
    - 0.0005
    normal:
    - 0.0
    - 0.0
    - 1.0
    material: glass
