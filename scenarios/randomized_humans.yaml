# High-density circle crossing with CrowdNav++'s randomised humans: speed and size vary.
name: randomized_humans
description: >-
  Circle crossing with randomised humans: high_density's CrowdSim crowd and random robot
  start and goal, but each of the 20 humans has a preferred speed drawn in [0.5, 1.5] m/s and
  a radius in [0.3, 0.5] m (CrowdNav++'s randomize_attributes ranges), drawn per episode.
layout:
  type: circle_crossing
  radius: 6.0           # m
  start_noise: [0.0, 2.0]  # m: CrowdSim's offset
  goal_noise: 1.0       # m at 1 m/s: scaled by each human's v_pref, as CrowdSim does
  gap: 0.25             # m
robots:
  - random_ends: {half_width: 6.0, min_distance: 8.0}
flow:
  on_arrival: respawn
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
