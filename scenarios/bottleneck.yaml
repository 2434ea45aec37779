# Bottleneck: a wall across the scene with a 1.2 m door; 10 ORCA humans cross it both ways.
name: bottleneck
description: >-
  Bottleneck: a 12 m wall at y = 0 with a 1.2 m door in its middle; 10 humans driven by CrowdSim's ORCA (radii inflated by 0.16 m, every other human avoided)
  start on either side and cross through the door, with continuous flow; the robot goes from
  (0, -4) to (0, 4) through the same door.
layout:
  type: bottleneck
  door_width: 1.2       # m
  wall_length: 12.0     # m
robots:
  - start: [0.0, -4.0]
    goal: [0.0, 4.0]
humans:
  count: 10
  planner: orca
scoring:
  tau_S: 0.1
protocol:
  seeds: 10
  episodes: 500
