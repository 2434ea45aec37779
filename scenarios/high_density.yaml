# High-density circle crossing (SPEC section 2): 20 ORCA humans on a 6 m circle.
name: high_density
description: >-
  Circle crossing, high density: 20 humans driven by ORCA start on a 6 m circle (jittered) and
  cross to the antipodal point, with continuous flow; the robot goes from (0, -4) to (0, 4).
layout:
  type: circle_crossing
  radius: 6.0          # m
  jitter: 1.0          # m: uniform noise in +-0.5 m, as CrowdNav draws it
robots:
  - start: [0.0, -4.0]  # m
    goal: [0.0, 4.0]    # m
    radius: 0.3         # m
    v_max: 1.0          # m/s
    sensing_range: 5.0  # m
humans:
  count: 20
  radius: 0.3           # m
  v_pref: 1.0           # m/s
  planner: orca
robot_visible: false
world:
  dt: 0.25              # s
  time_limit: 50.0      # s (SPEC choice: CrowdNav++'s default)
flow:
  enabled: true
  switch_period: 5.0    # s
  switch_prob: 0.5
scoring:
  tau_S: 0.1
protocol:
  seeds: 10
  episodes: 500
