# low_density under CrowdSim's placement rule, for results set beside CrowdSim's published tables:
# docs/definitions.md section 2, "Placement near the robot".
extends: low_density
name: low_density_crowdsim
description: >-
  low_density under CrowdSim's placement rule: a switched goal or a respawned human is also
  drawn clear of where the robot is now, so that no human is placed on the robot. The crowd
  then depends on the robot's path (it is not the same for every planner, as in
  low_density): for results set beside CrowdSim's published tables.
flow:
  clear_of: robots      # CrowdSim's rule; low_density keeps clear of the robot's start and goal only
