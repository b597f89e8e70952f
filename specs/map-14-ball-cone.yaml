version: 1
name: map-14-ball-cone
# A ball of #14 (cubes and triangular prisms) onto a cone. Ten of the ball's 49 cells have
# every vertex on its boundary (shell cells: the cubes at its poles, the cells at its equator);
# with the boundary on the cone's surface, the cube facing the base would lie flat on it, so
# the placement gives it the base to itself and keeps its upper vertices off the base.
# Where that is not enough (the faces of a box in a union) the mapping starts again with the
# boundary along rays from the target's centre (docs/mapping.md); onto a plain box nothing
# keeps them yet, and shell_cells: drop leaves such cells out (docs/templates.md).
template: {plugin: honeycomb, params: {number: 14, ball: {radius: 20}, edge: 10}}
target: {shape: cone, params: {radius: 15, height: 30}}
mapping: {plugin: harmonic}
