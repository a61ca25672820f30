# A linear cantilever under a ramped end force, solved quasi-statically (no DEM): the tip
# deflection is Timoshenko's P L^3 / (3 E I) + P L / (k G A).
name: cantilever_static
time: {dt: 0.25, end: 1.0}
output: {dir: out, every: 0.25}
structures:
  - name: rod
    kind: beam
    model: linear
    material: {young: 2.1e11, poisson: 0.3, density: 8000.0}
    geometry: {start: [0, 0, 0], end: [0, 0, 1.0]}
    section: {shape: circle, radius: 0.01}
    elements: {count: 4, nodes: 3}
    integrator: {scheme: static}
    supports: [{at: start, fix: all}]
    loads: [{at: end, force: [10.0, 0, 0], ramp: {until: 0.5}}]
