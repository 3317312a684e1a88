# The success-directed pilot (experiments/sweeps/fair_sharp.sh): the test task of the
# narrow-speed-term training course; everything else is given as flags, as in fair_arms.sh.
tests:
  train-stairs-sharp: [str]
