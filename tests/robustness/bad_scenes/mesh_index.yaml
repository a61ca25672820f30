# a mesh whose triangle refers to node 9 of 6
# expect: structures[0].mesh: given mesh file
name: mesh_shell
time:
  dt: 0.0001
  end: 0.001
output:
  dir: out
  every: 0.0001
structures:
- name: plate
  kind: shell
  model: linear
  material:
    young: 70000000000.0
    poisson: 0.3
    density: 2700.0
  mesh: tri6_index.msh
  thickness: 0.001
  supports:
  - box:
    - - -1
      - -1
      - -1
    - - 1
      - 1
      - 1
    fix: all
