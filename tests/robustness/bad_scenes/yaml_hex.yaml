# a hexadecimal integer (16 for a YAML 1.1 reader)
# expect: structures[0].elements.count: given '0x10', a hexadecimal integer
name: rod_impact
time:
  dt: 2.0e-06
  end: 2.0e-05
output:
  dir: out
  every: 2.0e-06
dem:
  engine: liggghts
  domain:
  - - -0.3
    - -0.1
    - -0.05
  - - 0.7
    - 0.1
    - 0.6
  gravity:
  - 0.0
  - 0.0
  - 0.0
  materials:
    particle:
      young: 1.0e10
      poisson: 0.45
      density: 1300.0
      restitution: 1.0
      friction: 0.0
  particles:
  - material: particle
    radius: 0.01
    position:
    - 0.04
    - 0.0
    - 0.45
    velocity:
    - -60.0
    - 0.0
    - 0.0
structures:
- name: rod
  kind: beam
  model: nonlinear
  material:
    young: 2.1e11
    poisson: 0.3
    density: 8000.0
  geometry:
    start:
    - 0.0
    - 0.0
    - 0.0
    end:
    - 0.0
    - 0.0
    - 0.5
  section:
    shape: circle
    radius: 0.025
  elements:
    count: 0x10
    nodes: 3
  integrator:
    scheme: newmark
    beta: 0.25
    gamma: 0.5
  supports:
  - at: start
    fix: all
  gravity: false
contact:
- between:
  - particle
  - rod
  model: penalty
  stiffness: 1.41e7
  damping: 0.0
  friction: 0.0
coupling:
  scheme: staggered
  substeps: 1
  iterations: 1
  tolerance: 1.0e-06
  relaxation: none
