# A leader and its follower, side by side, past one disc.
name: pair
iterations: 100
side: left

goal:
  position: [40.0, 40.0]

robots:
  - name: leader
    role: leader
    start: [0.0, 0.0]
  - name: follower
    role: follower
    follows: leader
    start: [-4.0, 2.0]
    min_distance: 2.0

obstacles:
  - position: [20.0, 19.0]
    radius: 2.0
