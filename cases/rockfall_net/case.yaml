# A boulder falls onto a rockfall barrier of five parallel steel ropes clamped at both ends:
# a heavy body on light, flexible structures (see README.md for the choices and the numbers).
name: rockfall_net

time:
  dt: 2.0e-4          # the coupling and structure step [s]
  end: 0.2            # impact, stop and rebound [s]

output:
  dir: results/rockfall_net
  every: 2.0e-3       # one frame every 10 steps [s]

dem:
  engine: liggghts
  domain: [[-0.2, 0.2, -0.8], [2.2, 1.8, 1.2]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    granite: {young: 5.0e10, poisson: 0.25, density: 2650.0, restitution: 1.0, friction: 0.0}
  particles:
    - material: granite
      radius: 0.3                      # 300 kg
      position: [1.0, 1.0, 0.315]      # 5 mm above the middle rope's contact spheres
      velocity: [0.0, 0.0, -5.0]       # falling at 5 m/s (a drop of 1.27 m)

structures:                            # 4.93 kg each, 24.7 kg in all: the boulder is 12 x heavier
  - name: rope0
    kind: beam
    material: {young: 2.1e11, poisson: 0.3, density: 7850.0}
    geometry: {start: [0.0, 0.8, 0.0], end: [2.0, 0.8, 0.0]}
    section: {shape: circle, radius: 0.01}
    elements: {count: 20, nodes: 3}
    contact: {spacing: 0.05}         # spheres at the nodes: the boulder dips 1 mm between them
    supports: [{at: start, fix: all}, {at: end, fix: all}]
    gravity: false
  - name: rope1
    kind: beam
    material: {young: 2.1e11, poisson: 0.3, density: 7850.0}
    geometry: {start: [0.0, 0.9, 0.0], end: [2.0, 0.9, 0.0]}
    section: {shape: circle, radius: 0.01}
    elements: {count: 20, nodes: 3}
    contact: {spacing: 0.05}         # spheres at the nodes: the boulder dips 1 mm between them
    supports: [{at: start, fix: all}, {at: end, fix: all}]
    gravity: false
  - name: rope2
    kind: beam
    material: {young: 2.1e11, poisson: 0.3, density: 7850.0}
    geometry: {start: [0.0, 1.0, 0.0], end: [2.0, 1.0, 0.0]}
    section: {shape: circle, radius: 0.01}
    elements: {count: 20, nodes: 3}
    contact: {spacing: 0.05}         # spheres at the nodes: the boulder dips 1 mm between them
    supports: [{at: start, fix: all}, {at: end, fix: all}]
    gravity: false
  - name: rope3
    kind: beam
    material: {young: 2.1e11, poisson: 0.3, density: 7850.0}
    geometry: {start: [0.0, 1.1, 0.0], end: [2.0, 1.1, 0.0]}
    section: {shape: circle, radius: 0.01}
    elements: {count: 20, nodes: 3}
    contact: {spacing: 0.05}         # spheres at the nodes: the boulder dips 1 mm between them
    supports: [{at: start, fix: all}, {at: end, fix: all}]
    gravity: false
  - name: rope4
    kind: beam
    material: {young: 2.1e11, poisson: 0.3, density: 7850.0}
    geometry: {start: [0.0, 1.2, 0.0], end: [2.0, 1.2, 0.0]}
    section: {shape: circle, radius: 0.01}
    elements: {count: 20, nodes: 3}
    contact: {spacing: 0.05}         # spheres at the nodes: the boulder dips 1 mm between them
    supports: [{at: start, fix: all}, {at: end, fix: all}]
    gravity: false

contact:
  - {between: [granite, rope0], model: penalty, stiffness: 1.0e7, damping: 0.0, friction: 0.0}
  - {between: [granite, rope1], model: penalty, stiffness: 1.0e7, damping: 0.0, friction: 0.0}
  - {between: [granite, rope2], model: penalty, stiffness: 1.0e7, damping: 0.0, friction: 0.0}
  - {between: [granite, rope3], model: penalty, stiffness: 1.0e7, damping: 0.0, friction: 0.0}
  - {between: [granite, rope4], model: penalty, stiffness: 1.0e7, damping: 0.0, friction: 0.0}

coupling:
  scheme: staggered
  iterations: 50                       # a heavy body on light structures: iterate every step
  tolerance: 1.0e-8
  relaxation: iqn-ils
