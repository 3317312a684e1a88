# The distance-feedback pilot (experiments/sweeps/fair_tracking.sh): the sweep scores each
# run on the unchanged STR test (the policy is told the profile alone there); the script
# adds the STR test with the distance error in the command (envs/variants/str-tracking.yaml).
tests:
  train-stairs-tracking: [str]
  train-stairs-tracking-back: [str]
  train-stairs-tracking-sharp: [str]
  train-stairs-tracking-hold: [str]
  train-stairs-tracking-stop: [str]
  train-stairs-tracking-still: [str]
