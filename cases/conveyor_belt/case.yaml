# A flat rubber-like belt (a thin shell strip 0.6 m x 0.1 m) runs at 1 m/s over five supports 0.15 m
# apart (line supports across the strip: three idlers, rollers that fix only the vertical
# displacement, and a pulley at each end that also holds its slope). An
# inlet feeds 0.2 kg/s of glass beads (r 3 mm) at belt speed just above the belt near its tail; they
# ride to its head and fall into an outlet box past the far end. README.md: the physics, the checks
# (mass on the belt = feed x travel time; load = weight on the belt; grains at belt speed; sag between
# idlers = the continuous-beam closed form).
name: conveyor_belt

time:
  dt: 1.0e-4          # the belt's and the coupling step [s]
  end: 1.0            # [s]: a grain rides the belt for 0.583 s; steady from about 0.65 s

output:
  dir: results/conveyor_belt
  every: 5.0e-3       # one frame every 50 steps [s]
  paraview: false

dem:
  engine: liggghts
  # the belt (and its sag of a few mm), the feed above its tail, and the fall past its head
  domain: [[-0.02, -0.06, -0.05], [0.70, 0.06, 0.05]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    bead: {young: 1.0e7, poisson: 0.3, density: 2500.0, restitution: 0.3, friction: 0.5,
           rolling_friction: 0.05}
  inlets:
    # a box 2 lattice cells (15.6 mm) high just above the belt: the beads enter moving at belt speed
    # with no vertical velocity and drop at most 12 mm onto the belt (x 5..29 mm, y +-35 mm)
    - region: {box: [[0.005, -0.035, 0.005], [0.029, 0.035, 0.0206]]}
      material: bead
      radius: 3.0e-3
      mass_rate: 0.2        # [kg/s]: 707 beads per second, 0.2 kg per metre of belt at 1 m/s
      velocity: [1.0, 0.0, 0.0]
      seed: 15
  outlets:
    - box: [[0.62, -0.06, -0.05], [0.70, 0.06, 0.05]]   # past the head (x = 0.6 m)

structures:
  - name: belt
    kind: shell
    model: linear             # sag 1.3 mm over 0.15 m spans, ends free along the belt: see README.md
    geometry: {kind: rectangle, origin: [0.0, -0.05, 0.0], u: [0.6, 0.0, 0.0], v: [0.0, 0.1, 0.0],
               divisions: [32, 8]}        # 512 six-node triangles, 1105 nodes; 8 cells per span
    thickness: 4.0e-3
    material: {young: 4.0e6, poisson: 0.0, density: 1200.0}   # rubber-like; nu = 0: README.md
    gravity: false            # the grains' load alone (the belt's own weight: README.md)
    damping: {mass: 40.0}     # Rayleigh: 30 % of critical at an empty span's 10.5 Hz, 36 % loaded (8.9 Hz)
    contact_side: mid         # the faces' friction moment makes this soft belt unstable: README.md
    surface_velocity: [1.0, 0.0, 0.0]
    supports:
      # lines across the belt (a thin box holds one line of nodes): the pulleys at x = 0 and 0.6 m
      # (the belt leaves them tangentially: slope ry = 0), the idlers at 0.15, 0.3, 0.45 m (rollers:
      # only the vertical displacement fixed)
      - {box: [[-0.001, -0.06, -0.01], [0.001, 0.06, 0.01]], fix: [ux, uz, ry]}   # tail pulley: held along x
      - {box: [[0.149, -0.06, -0.01], [0.151, 0.06, 0.01]], fix: [uz]}
      - {box: [[0.299, -0.06, -0.01], [0.301, 0.06, 0.01]], fix: [uz]}
      - {box: [[0.449, -0.06, -0.01], [0.451, 0.06, 0.01]], fix: [uz]}
      - {box: [[0.599, -0.06, -0.01], [0.601, 0.06, 0.01]], fix: [uz, ry]}          # head pulley
      - {box: [[-0.001, -0.001, -0.01], [0.001, 0.001, 0.01]], fix: [uy]}   # one node: no sideways drift

contact:
  - {between: [bead, belt], model: penalty, stiffness: 500.0, restitution: 0.3, friction: 0.5}
  - {between: [bead, bead], model: penalty, stiffness: 500.0, restitution: 0.3, friction: 0.5}

coupling:
  substeps: 4             # DEM dt 2.5e-5 s: 1/95 of a bead's contact period on the belt (2.4 ms)
  # Two iterations per step with Aitken relaxation: the plain staggering is unstable once the beads
  # cover the belt (energy created at the interface from about 0.25 s; also with explicit relaxation
  # 0.1 and with half the step: README.md).
  iterations: 2
  relaxation: aitken
