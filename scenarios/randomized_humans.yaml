# High-density circle crossing with CrowdNav++'s randomised humans: speed and size vary.
name: randomized_humans
description: >-
  Circle crossing with randomised humans: 20 humans driven by ORCA on a 6 m circle, each with
  a preferred speed drawn in [0.5, 1.5] m/s and a radius in [0.3, 0.5] m (CrowdNav++'s
  ranges), with continuous flow; the robot goes from (0, -4) to (0, 4).
layout:
  type: circle_crossing
  radius: 6.0           # m
  jitter: 1.0           # m
robots:
  - start: [0.0, -4.0]
    goal: [0.0, 4.0]
humans:
  count: 20
  planner: orca
  radius_range: [0.3, 0.5]    # m
  v_pref_range: [0.5, 1.5]    # m/s
scoring:
  tau_S: 0.1
protocol:
  seeds: 10
  episodes: 500
