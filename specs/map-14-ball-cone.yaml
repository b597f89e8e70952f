version: 1
name: map-14-ball-cone
# A ball of #14 (cubes and triangular prisms) onto a cone. Ten of the ball's 49 cells have
# every vertex on its boundary (shell cells: the cubes at its poles, the cells at its equator);
# with the boundary on the cone's surface, the one facing the base would lie flat on it.
# shell_cells: drop leaves them out (docs/templates.md), and the 39 cells map cleanly.
template: {plugin: honeycomb, params: {number: 14, ball: {radius: 20}, edge: 10, shell_cells: drop}}
target: {shape: cone, params: {radius: 15, height: 30}}
mapping: {plugin: harmonic}
