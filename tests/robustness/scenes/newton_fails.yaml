# A nonlinear cantilever under a growing end force (Newmark), with a Newton loop allowed only 5
# iterations: steps 1-3 converge, step 4 (tip rotation large) does not. The run must stop with a
# DivergenceError (exit 4) naming the step and its residual history, keeping frames 0-3.
name: newton_fails
time: {dt: 1.0e-3, end: 2.0e-2}
output: {dir: out, every: 1.0e-3}
structures:
  - name: rod
    kind: beam
    model: nonlinear
    material: {young: 2.1e11, poisson: 0.3, density: 8000.0}
    geometry: {start: [0, 0, 0], end: [0, 0, 1.0]}
    section: {shape: circle, radius: 0.01}
    elements: {count: 4, nodes: 3}
    integrator: {scheme: newmark, beta: 0.25, gamma: 0.5}
    newton: {tolerance: 1.0e-8, max_iterations: 5}
    supports: [{at: start, fix: all}]
    loads: [{at: end, force: [2.0e4, 0, 0], ramp: {until: 4.0e-3}}]
