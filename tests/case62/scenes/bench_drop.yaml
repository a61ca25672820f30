# 20 grains of case 6.2 dropped from a few mm onto the reduced trough: contact within 200 steps.
# Used by test_case62_bench.py (gipsy bench on a scene whose structure takes load).
name: bench_drop
time: {dt: 1.0e-4, end: 0.03}
output: {dir: out, every: 1.0e-3, paraview: false}
dem:
  domain: [[-0.02, -0.05, -0.03], [0.17, 0.05, 0.09]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    grain: {young: 1.0e6, poisson: 0.3, density: 2000.0, restitution: 0.5, friction: 0.3}
  particles:
    - {material: grain, radius: 1.0e-3, count: 20, seed: 7, arrangement: lattice,
       region: {box: [[0.06, -0.006, 0.0025], [0.09, 0.006, 0.0060]]}}
structures:
  - name: chute
    kind: shell
    model: nonlinear
    material: {young: 7.0e10, poisson: 0.3, density: 2700.0}
    mesh: ../../../cases/grains_on_shell/chute_reduced.msh
    thickness: 1.0e-3
    damping: {mass: 20.0}
    newton: {modified: true}
    supports: [{group: clamped, fix: all}]
contact:
  - {between: [grain, chute], model: penalty, stiffness: 2.98e2, damping: 0.02, friction: 0.3}
coupling: {substeps: 5}
