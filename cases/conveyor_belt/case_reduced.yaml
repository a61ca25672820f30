# The conveyor belt reduced for tests/conveyor (a few seconds): the same feed, belt speed, belt
# section and contact as case.yaml, on a belt of 0.15 m over idlers 0.075 m apart (coarse mesh,
# twice the step). A grain rides it for 0.133 s; the first ones reach the outlet after 0.14 s.
name: conveyor_belt_reduced

time:
  dt: 2.0e-4
  end: 0.24

output:
  dir: results/conveyor_belt_reduced
  every: 2.0e-3
  paraview: false

dem:
  engine: liggghts
  domain: [[-0.02, -0.06, -0.05], [0.25, 0.06, 0.05]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    bead: {young: 1.0e7, poisson: 0.3, density: 2500.0, restitution: 0.3, friction: 0.5,
           rolling_friction: 0.05}
  inlets:
    - region: {box: [[0.005, -0.035, 0.005], [0.029, 0.035, 0.0206]]}
      material: bead
      radius: 3.0e-3
      mass_rate: 0.2
      velocity: [1.0, 0.0, 0.0]
      seed: 15
  outlets:
    - box: [[0.17, -0.06, -0.05], [0.25, 0.06, 0.05]]

structures:
  - name: belt
    kind: shell
    model: linear
    geometry: {kind: rectangle, origin: [0.0, -0.05, 0.0], u: [0.15, 0.0, 0.0], v: [0.0, 0.1, 0.0],
               divisions: [6, 2]}
    thickness: 4.0e-3
    material: {young: 4.0e6, poisson: 0.0, density: 1200.0}
    gravity: false
    damping: {mass: 40.0}
    contact_side: mid
    surface_velocity: [1.0, 0.0, 0.0]
    supports:
      - {box: [[-0.001, -0.06, -0.01], [0.001, 0.06, 0.01]], fix: [ux, uz, ry]}
      - {box: [[0.074, -0.06, -0.01], [0.076, 0.06, 0.01]], fix: [uz]}
      - {box: [[0.149, -0.06, -0.01], [0.151, 0.06, 0.01]], fix: [uz, ry]}
      - {box: [[-0.001, -0.001, -0.01], [0.001, 0.001, 0.01]], fix: [uy]}

contact:
  - {between: [bead, belt], model: penalty, stiffness: 500.0, restitution: 0.3, friction: 0.5}
  - {between: [bead, bead], model: penalty, stiffness: 500.0, restitution: 0.3, friction: 0.5}

coupling:
  substeps: 8             # DEM dt 2.5e-5 s, as in case.yaml
