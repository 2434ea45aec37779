# Corridor with a bidirectional flow: 10 ORCA humans in a 3 m wide, 14 m long corridor.
name: corridor
description: >-
  Corridor: two walls 3 m apart and 16 m long; 10 humans driven by CrowdSim's ORCA (radii inflated by 0.16 m, every other human avoided) walk from one end to
  the other, both ways, with continuous flow; the robot goes up the corridor from (0, -5) to
  (0, 5) against half of the crowd.
layout:
  type: corridor
  length: 16.0          # m
  width: 3.0            # m
  end_zone: 3.0         # m
robots:
  - start: [0.0, -5.0]
    goal: [0.0, 5.0]
humans:
  count: 10
  planner: orca
scoring:
  tau_S: 0.1
protocol:
  seeds: 10
  episodes: 500
