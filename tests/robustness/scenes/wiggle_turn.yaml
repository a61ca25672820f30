# DEM only: spheres riding a floor that wiggles up and down (a plane, A w^2 = 0.5 g) and one on a
# turntable (an STL mesh, turning about z), with friction. Used by the moving-wall restart test:
# the restart at step 500 falls in mid-motion (the floor at its top, decelerating at 0.5 g; the table
# turned by 0.1 turn), with every sphere in contact.
name: wiggle_turn
time: {dt: 1.0e-4, end: 0.1}   # 1000 steps
output: {dir: out, every: 0.01}
dem:
  domain: [[-0.05, -0.05, -0.05], [0.05, 0.05, 0.05]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    glass: {young: 1.0e6, poisson: 0.3, density: 2500.0, restitution: 0.3, friction: 0.5}
  particles:
    - {material: glass, radius: 0.005, position: [-0.03, 0.011, -0.015], velocity: [0.0, 0.0, 0.157]}
    - {material: glass, radius: 0.005, position: [-0.03, -0.011, -0.0151], velocity: [0.01, 0.0, 0.157]}
    - {material: glass, radius: 0.005, position: [0.025, 0.0, 0.0051], velocity: [0.0, 0.0628, 0.0]}
  walls:
    - {plane: true, point: [0.0, 0.0, -0.02], normal: [0.0, 0.0, 1.0], material: glass,
       wiggle: {amplitude: [0.0, 0.0, 0.005], period: 0.2}}
    - {mesh: table.stl, material: glass, rotate: {axis: [0, 0, 1], point: [0.02, 0.0, 0.0], period: 0.5}}
