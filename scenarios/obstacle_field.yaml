# Static obstacles field: square crossing among 6 random boxes, drawn anew for every episode.
name: obstacle_field
description: >-
  Static obstacles field: 6 axis-aligned boxes (sides 0.4 to 1.2 m) are scattered in a 10 m
  square, anew for every episode and kept 1 m clear of the robot's start and goal; 12 humans
  driven by CrowdSim's ORCA (radii inflated by 0.16 m) cross the square side to side among them, with continuous flow; the robot
  goes from (0, -4) to (0, 4).
layout:
  type: obstacle_field
  width: 10.0           # m
  n_obstacles: 6
  size_min: 0.4         # m
  size_max: 1.2         # m
  clearance: 1.0        # m
robots:
  - start: [0.0, -4.0]
    goal: [0.0, 4.0]
humans:
  count: 12
  planner: orca
scoring:
  tau_S: 0.1
protocol:
  seeds: 10
  episodes: 500
