name: string duration
duration: "5"
dt: 0.5
goal: {position: [10.0, 0.0]}
robots:
  - {name: r, role: leader, start: [0.0, 0.0]}
