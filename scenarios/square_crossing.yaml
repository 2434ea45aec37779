# Square crossing (CrowdNav's second scene): 20 ORCA humans cross a 10 m square side to side.
name: square_crossing
description: >-
  Square crossing: 20 humans driven by CrowdSim's ORCA (radii inflated by 0.16 m, every other human avoided) start in one half of a 10 m square and cross to a
  random point of the other half, with continuous flow; the robot goes from (0, -4) to (0, 4),
  across their paths.
layout:
  type: square_crossing
  width: 10.0           # m
robots:
  - start: [0.0, -4.0]
    goal: [0.0, 4.0]
humans:
  count: 20
  planner: orca
scoring:
  tau_S: 0.1
protocol:
  seeds: 10
  episodes: 500
