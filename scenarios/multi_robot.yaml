# Multi-robot circle crossing: 3 robots driven by the planner under test among 10 ORCA humans.
name: multi_robot
description: >-
  Multi-robot: three robots start 120 degrees apart on a 4 m circle and cross to the antipodal
  point, all driven by the planner under test, among 10 humans driven by CrowdSim's ORCA (radii
  inflated by 0.16 m, every other human avoided) on a 5 m circle with continuous flow; starts
  are offset by U[-0.5, 0.5) m per axis (CrowdNav's centred offset, which keeps the scene's
  symmetry) and an arrived human gets a new goal where it stands. Humans do not see the robots; the robots see each other. Metrics are
  per robot: each robot's episode is one record, and a robot-robot contact is a collision.
layout:
  type: circle_crossing
  radius: 5.0           # m
  start_noise: [-0.5, 0.5]  # m: CrowdNav's centred offset, kept for the 120-degree symmetry
robots:
  - start: [0.0, -4.0]
    goal: [0.0, 4.0]
  - start: [3.4641, 2.0]
    goal: [-3.4641, -2.0]
  - start: [-3.4641, 2.0]
    goal: [3.4641, -2.0]
humans:
  count: 10
  planner: orca
scoring:
  tau_S: 0.1
protocol:
  seeds: 10
  episodes: 500
