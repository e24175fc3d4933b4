name: bad
iterations: 50
goal:
  position:
  - 40.0
  - 40.0
  tolerance: .inf
robots:
- name: leader
  role: leader
  start:
  - 0.0
  - 0.0
- name: follower
  role: follower
  follows: leader
  start:
  - 10.0
  - 0.0
  min_distance: 2.0
obstacles:
- position:
  - 20.0
  - 18.0
- position:
  - 30.0
  - 25.0
  radius: 1.0
