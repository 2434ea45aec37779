# The runs that made the four shipped policies (planners/checkpoints/), as one plan:
#
#   python training/lineage.py show                    # every chain, its steps, and its checks
#   python training/lineage.py run intention_gru_low   # train that chain again (resumable)
#
# runs: each training run of a chain, by name.
#   config: its training config (a path relative to this file).
#   start:  where its weights begin (none: from scratch):
#     run:   the run it starts from;
#     steps: that run's env steps at the hand-off (a snapshot, checkpoints/step_<steps>.pt,
#            or the run's end);
#     take:  state  - the training state: actor, critic and action std;
#            policy - the policy exported there (what the run shipped): the actor alone, the
#                     critic fresh, as a start from a shipped NAME.pt is.
#   The config's own init_from names where the run began when it was trained (a run folder on
#   that machine, or a planners/checkpoints/ file of an earlier commit); `start` replaces it.
#   Each run is trained to the largest step anything here takes from it, in one go.
# shipped: each shipped policy, the run and step it was exported from.
#
# Traced from the policies' JSONs in git (init_from, init_steps, exported_from, config) and
# planners/checkpoints/README.md, whose sections tell why each stage was run.

runs:
  intention_gru_high:                 # the base recipe at high density, from scratch
    config: intention_gru_high.yaml
  intention_gru_traj_high:            # + the curvature term, from the base run at 5e6
    config: intention_gru_traj_high.yaml
    start: {run: intention_gru_high, steps: 5000160, take: state}
  traj_curriculum_low:                # that _Traj run at 7e6, trained on low density
    config: probes/traj_curriculum_low.yaml
    start: {run: intention_gru_traj_high, steps: 7000320, take: state}
  budget_traj_low:                    # on to the budget, at 1e-5 (shipped before: git 3e13cb4)
    config: probes/budget_traj_low.yaml
    start: {run: traj_curriculum_low, steps: 500160, take: policy}
  traj_high_from_traj_low:            # the smooth low-density _Traj policy, back on high density
    config: probes/traj_high_from_traj_low.yaml
    start: {run: budget_traj_low, steps: 1500000, take: state}
  traj_high_from_curriculum_lam025:   # forked at +3.5e6 with the curvature term at lam_c 0.25
    config: probes/traj_high_from_curriculum_lam025.yaml
    start: {run: traj_high_from_traj_low, steps: 3500160, take: state}
  curriculum_low_policy:              # the base policy at 9e6, trained on low density
    config: probes/curriculum_low_policy.yaml
    start: {run: intention_gru_high, steps: 9000000, take: policy}
  base_high_stdfloor_seed1:           # the base recipe with a 0.25 m/s floor under the std, seed 1
    config: probes/base_high_stdfloor_seed1.yaml
  base_high_disc05_stage:             # a last stage: the discomfort zone at 0.5 m
    config: probes/base_high_disc05_stage.yaml
    start: {run: base_high_stdfloor_seed1, steps: 10000320, take: state}
  budget_base_high:                   # on to the budget, at 1e-5 (shipped before: git 3e13cb4)
    config: probes/budget_base_high.yaml
    start: {run: base_high_disc05_stage, steps: 750240, take: policy}

shipped:
  intention_gru_low: {run: curriculum_low_policy, steps: 1000320}
  intention_gru_traj_low: {run: budget_traj_low, steps: 1500000}
  intention_gru_high: {run: budget_base_high, steps: 3000000}
  intention_gru_traj_high: {run: traj_high_from_curriculum_lam025, steps: 1000320}
