version: 1
name: map-14-ball-union
# archcad-test: slow (about 40 s: the untangling first, then the start along rays)
# The whole #14 ball, shell cells included, onto a box with a sphere at one end. With the
# boundary by closest points, the cubes at the ball's poles face the box's flat faces and
# the untangler leaves vertices near, not on, the surface; harmonic then maps again with
# the boundary along rays from the target's centre (inside the sphere), which puts the
# shell cells on the sphere or across the box's edges: every vertex on the surface, no
# cell flat (docs/mapping.md, "The boundary along rays from the centre").
template: {plugin: honeycomb, params: {number: 14, ball: {radius: 20}, edge: 10}}
target:
  union:
    - {shape: box, params: {size: [30, 15, 15]}}
    - {shape: sphere, params: {radius: 10}, translate: [15, 0, 0]}
mapping: {plugin: harmonic}
