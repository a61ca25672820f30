# Case 6.2 with a stream (issue #15): the reduced chute fed by an inlet instead of a container.
# Grains enter at a given mass rate just above the chute's clamped (upper) end, roll and slide down
# the trough and leave over its free (lower) end, where an outlet removes them. See README.md,
# "Case 6.2 with a stream".
#
# The chute is inclined by tilting gravity, not the mesh: g = 9.81 m/s^2 at 15 degrees from the
# trough's normal, towards its free end (x), i.e. [9.81 sin 15, 0, -9.81 cos 15]. That is the same
# physics as a trough inclined by 15 degrees under vertical gravity (the shell's own weight tilts
# with it), keeps the reduced case's mesh (chute_reduced.msh) and the inlet's axis-aligned faces,
# and makes the trough's normal (z) and downhill (x) components of the load direct outputs.
name: grains_on_shell_stream

time:
  dt: 1.0e-4          # the paper's time step: the coupling and shell step [s]
  end: 1.0            # [s] the stream fills the chute by about 0.35 s; 0.5-1.0 s is steady

output:
  dir: results/grains_on_shell_stream
  every: 1.0e-3       # a frame every 10 steps: the load-weight balance is made frame to frame
  paraview: false

dem:
  engine: liggghts
  # The trough (x 0..0.15 m), room behind its clamped end and after its free end for the outlets.
  domain: [[-0.02, -0.05, -0.03], [0.19, 0.05, 0.05]]
  gravity: [2.5390, 0.0, -9.4757]   # 9.81 m/s^2 at 15 degrees: the chute inclined by 15 degrees
  materials:
    grain: {young: 1.0e6, poisson: 0.3, density: 2000.0, restitution: 0.5, friction: 0.3,
            rolling_friction: 0.05}
  inlets:
    # A face across the trough's bottom 10 mm from the clamped end, the spheres entering downhill
    # (+x) at 0.25 m/s in a layer 2.6 mm thick: 4 x 2 cells, their centres 3.5 and 6.1 mm above
    # the trough's lowest line (the bottom layer of grains rolls at 1.5 mm), so they drop 2-5 mm.
    - region: {rectangle: {center: [0.010, 0.0, 0.0057], size: [0.011, 0.0070], normal: [1.0, 0.0, 0.0]}}
      material: grain
      radius: 1.0e-3
      mass_rate: 4.0e-3   # [kg/s]: 477 grains per second (8.38e-6 kg each)
      velocity: [0.25, 0.0, 0.0]
      seed: 62
  outlets:
    - box: [[0.17, -0.05, -0.03], [0.19, 0.05, 0.05]]     # after the free end (x > L + 20 mm)
    - box: [[-0.02, -0.05, -0.03], [0.17, 0.05, -0.006]]  # below the chute (grains that fell off)

structures:
  - name: chute
    kind: shell
    # The grains bend this chute by about 1 um and rotate it by 4e-5 rad (README.md): the linear
    # shell answers what the nonlinear one does (0.015 % on the load) at a quarter of its cost.
    model: linear
    material: {young: 7.0e10, poisson: 0.3, density: 2700.0}
    mesh: chute_reduced.msh        # 120 six-node triangles, 273 nodes (make_mesh.py --nx 10 --ny 6)
    thickness: 1.0e-3
    damping: {mass: 20.0}         # Rayleigh, about 1.6 % of critical at 200 Hz
    integrator: {scheme: newmark, beta: 0.25, gamma: 0.5}
    supports:
      - {group: clamped, fix: all}

contact:
  - between: [grain, chute]
    model: penalty
    stiffness: 2.98e2   # the paper's penalty [N/m]
    damping: 0.02       # [N s/m], about 20 % of critical for one grain
    friction: 0.3

coupling:
  scheme: staggered
  substeps: 5           # DEM dt 2e-5 s: 8 % of the grains' Rayleigh time (2.5e-4 s)
  relaxation: 0.1       # as case_reduced.yaml
