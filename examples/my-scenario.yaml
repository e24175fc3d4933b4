# A scenario of your own (YAML; TOML and JSON take the same keys): paper scenario 1's robot
# and goal, with three obstacles just off the start-goal diagonal instead of on it.
name: my-scenario
description: "One robot, three obstacles near (not on) the diagonal"
iterations: 100
method: perpendicular
side: right
dt: 2.0

forces:
  k_r: 100.0
  safety_distance: 0.0
  epsilon: 1.0e-3

goal:
  position: [100.0, 100.0]
  tolerance: 2.0

robots:
  - name: leader
    role: leader
    start: [0.0, 0.0]
    k_a: 1.0

obstacles:
  - position: [30.0, 31.0]
  - position: [50.0, 49.0]
    radius: 1.0
  - position: [70.0, 70.5]
