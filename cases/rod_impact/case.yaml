# Paper case 6.1 (Andreotti, Campello & Gay Neto 2020; after Gay Neto & Campello 2017):
# a single particle strikes a clamped flexible rod. See README.md for the choices made.
name: rod_impact

time:
  dt: 2.0e-6        # the paper's time step, same for DEM and FEM [s]
  end: 0.01         # the paper's final time [s]

output:
  dir: results/rod_impact
  every: 2.0e-5     # one frame every 10 steps [s]

dem:
  engine: liggghts
  domain: [[-0.30, -0.10, -0.05], [0.70, 0.10, 0.60]]   # holds the rebound path to t_end (x ~ 0.63 m)
  gravity: [0.0, 0.0, 0.0]
  materials:
    particle: {young: 1.0e10, poisson: 0.45, density: 1300.0, restitution: 1.0, friction: 0.0}
  particles:
    - material: particle
      radius: 0.01
      position: [0.040, 0.0, 0.45]   # 5 mm gap to the rod's contact surface, at a node's height
      velocity: [-60.0, 0.0, 0.0]

structures:
  - name: rod
    kind: beam
    model: nonlinear
    material: {young: 2.1e11, poisson: 0.3, density: 8000.0}
    geometry: {start: [0.0, 0.0, 0.0], end: [0.0, 0.0, 0.5]}   # L = 0.5 m, see README
    section: {shape: circle, radius: 0.025}
    elements: {count: 10, nodes: 3}
    integrator: {scheme: newmark, beta: 0.25, gamma: 0.5}
    # modified Newton: the factorization is kept while the contraction is fast (the rod's
    # deflection is 0.35 mm); same answer as full Newton to 1e-10 relative, half the structure time
    newton: {modified: true}
    supports:
      - {at: start, fix: all}
    gravity: false

contact:
  - between: [particle, rod]
    model: penalty
    stiffness: 1.41e7   # the paper's penalty [N/m]
    damping: 0.0
    friction: 0.0

coupling:
  scheme: staggered
  substeps: 1
  iterations: 1
  tolerance: 1.0e-6
  relaxation: none
