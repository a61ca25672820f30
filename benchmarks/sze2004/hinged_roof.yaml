# Hinged cylindrical roof under a central point load: snap-through followed by arc length.
# Sze, Liu & Lo (2004), Finite Elem. Anal. Des. 40:1551-1569, section 3.8 (Table 9a: t 12.7,
# Table 9d: t 6.35; reference paths in tests/shell/_sze2004.py). One quarter of the 508 x 508
# roof: x along the axis from the centre (x = 0) to the free curved edge (x = 254), the angle
# from the crown (0) to the hinged straight edge (0.1 rad = 5.7296 deg). P_max = 3000 on the
# whole roof, so 750 on the quarter; the load factor of the arc-length run is P / P_max.
#   gipsy run benchmarks/sze2004/hinged_roof.yaml
#   gipsy run benchmarks/sze2004/hinged_roof.yaml --set structures.roof.thickness=6.35 \
#       --set structures.roof.geometry.divisions=[12,12]
name: sze2004_hinged_roof
time: {dt: 1.0, end: 36.0}          # one arc-length step per time step
output: {paraview: false}
structures:
  - name: roof
    kind: shell
    model: nonlinear
    material: {young: 3102.75, poisson: 0.3, density: 1.0}
    thickness: 12.7
    geometry: {kind: cylinder, radius: 2540.0, length: 254.0, angle: 5.729577951308232,
               divisions: [8, 8]}    # 8 x 8 squares of two six-node triangles: the nodes of 16 x 16 S4R
    bubble: true
    integrator:
      scheme: static
      control: {method: arc_length, initial: 0.05, max_ratio: 4.0}
    newton: {max_iterations: 30}
    supports:
      - {group: x0, fix: [ux, ry, rz]}      # symmetry plane x = 0
      - {group: crown, fix: [uy, rx, rz]}   # symmetry plane y = 0
      - {group: edge, fix: [ux, uy, uz]}    # the hinged straight edge
    loads:
      - {box: [[-0.01, -0.01, 2539.99], [0.01, 0.01, 2540.01]], force: [0.0, 0.0, -750.0]}
