# Clamped semi-cylindrical shell under a point load at the middle of its free end.
# Sze, Liu & Lo (2004), Finite Elem. Anal. Des. 40:1551-1569 (reference path, 40 x 40 S4R on half
# of the semi-cylinder, in tests/shell/_sze2004.py). Half of the semi-cylinder: x along the axis
# from the clamped end (x = 0) to the loaded free end (x = 3.048), the angle from the crown (0,
# the plane of symmetry through the load) to the straight edge (90 deg, on the symmetry plane
# z = 0 of the whole cylinder). P_max = 2000, so 1000 on the half, ramped to t = 1.
#   gipsy run benchmarks/sze2004/pinched_semicylinder.yaml
name: sze2004_pinched_semicylinder
time: {dt: 0.05, end: 1.0}
output: {paraview: false}
# The static scheme's trapezoidal booking of the load's work errs by 21 % after one step of
# 0.1 P_max here (W triples while P doubles from 0.05 to 0.1 P_max); the run monitor does not read
# that as energy from the coupling (gipsy_cosim/stability.py judges static structures by their
# interface books only), so the scene keeps the default monitor.
structures:
  - name: semi
    kind: shell
    model: nonlinear
    material: {young: 2.0685e7, poisson: 0.3, density: 1.0}
    thickness: 0.03
    geometry: {kind: cylinder, radius: 1.016, length: 3.048, angle: 90.0, divisions: [20, 20]}
    bubble: true
    integrator:
      scheme: static
      control: {method: load}
    newton: {max_iterations: 30}
    supports:
      - {group: x0, fix: all}               # the clamped end
      - {group: crown, fix: [uy, rx, rz]}   # symmetry plane y = 0
      - {group: edge, fix: [uz, rx, ry]}    # symmetry plane z = 0 of the whole cylinder
    loads:
      - {box: [[3.0479, -1.0e-4, 1.0159], [3.0481, 1.0e-4, 1.0161]], force: [0.0, 0.0, -1000.0],
         ramp: {until: 1.0}}
