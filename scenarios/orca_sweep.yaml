# A parameter sweep: the full-responsibility ORCA robot's time horizon, on low density.
name: orca_sweep
description: >-
  Parameter sweep on the low-density scene: the robot's ORCA (responsibility 1.0) with time
  horizons of 2, 5 and 10 s, one leaderboard row per setting. The scene is low_density's
  (CrowdSim's crowd, random robot start and goal).
layout:
  type: circle_crossing
  radius: 4.0
  start_noise: [0.0, 2.0]
  goal_noise: 1.0
  gap: 0.25
robots:
  - random_ends: {half_width: 6.0, min_distance: 8.0}
flow:
  on_arrival: respawn
humans:
  count: 5
  planner: orca
scoring:
  tau_S: 0.05
protocol:
  seeds: 10
  episodes: 500
planners:
  - name: orca_full
    sweep:
      time_horizon: [2.0, 5.0, 10.0]
