# Fig. 3a-c: the same sphere, its graph reconstructed to n_bc = 5 basic cycles and a
# mobile module on every cell. Two tetrahedra touch a single other cell and cannot be
# on a cycle, so boundary cells are kept first, not at any cost (keep: boundary_first).
# Among admissible modules the stiffest are chosen (modules: fewest_dof). The mobility
# depends on the graph the seed draws: seeds 0-9 give 7, 3, 2, 3, 5, 0, 5, 4, 4, 8 DOF
# (seed 5: a graph found after ~2,500 draws whose mobile modules lock up); seed 1 gives the
# paper's 3. With the smallest modules (fewest_faces) the same graphs give 6-13.
version: 1
name: fig3-sphere
seed: 1
template: {plugin: honeycomb, params: {number: 1, repeat: [2, 2, 2], edge: 10}}
target: {shape: sphere, params: {radius: 20}}
mapping: {plugin: ot, params: {samples: 8000}}
structure: {shrink: 0.5, boundary_tubes: true}
topology:
  strategy: greedy
  params: {n_bc: 5, keep: boundary_first, modules: fewest_dof}
kinematics:
  simulate: {step: 0.02, max_steps: 30, frames: 16}
fabrication: null
