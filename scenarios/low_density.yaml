# Low-density circle crossing as CrowdSim (CrowdNav++'s simulator) makes it: docs/definitions.md section 2.
name: low_density
description: >-
  Circle crossing, low density, as CrowdSim makes it: 5 humans driven by CrowdSim's ORCA
  (radii inflated by 0.16 m, every other human avoided) start on a 4.0 m circle offset by
  U[0, 2) m per axis and cross to the antipode; every 5 s each switches goal with probability
  0.5, and one that arrives is replaced by a freshly placed human. The robot's start and goal
  are drawn in [-6, 6]^2, at least 8 m apart.
layout:
  type: circle_crossing
  radius: 4.0          # m
  start_noise: [0.0, 2.0]  # m: CrowdSim's offset 2 (u1, u2), u ~ U[0, 1)
  goal_noise: 1.0      # m: a switched goal's noise, U[-0.5, 0.5) v_pref per axis
  gap: 0.25            # m: CrowdSim's discomfort_dist in its rejection test
robots:
  - random_ends:        # CrowdSim's holonomic rule
      half_width: 6.0   # m
      min_distance: 8.0 # m
    radius: 0.3         # m
    v_max: 1.0          # m/s
    sensing_range: 5.0  # m
humans:
  count: 5
  radius: 0.3           # m
  v_pref: 1.0           # m/s
  planner: orca         # CrowdSim's: radius_inflation 0.16 m, every neighbour, 5 s horizons
robot_visible: false
world:
  dt: 0.25              # s
  time_limit: 50.0      # s (CrowdNav++'s default)
flow:
  enabled: true
  switch_period: 5.0    # s
  switch_prob: 0.5
  on_arrival: respawn   # CrowdSim (holonomic): an arrived human is replaced
scoring:
  tau_S: 0.05
protocol:
  seeds: 10
  episodes: 500
