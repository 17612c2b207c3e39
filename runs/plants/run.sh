#!/usr/bin/env bash
# The committed runs of runs/plants/: MLAC-LLR and SAC-LLR, 5 seeds each, with the presets
# carried over to each environment (mlac.defaults), nothing tuned by hand.  Then the table:
#   python benchmarks/plants.py
set -euo pipefail
cd "$(dirname "$0")/../.."
train() {  # ENV FOLDER EPISODES
  for algo in mlac sac; do
    mlac train --algo "$algo" --approx llr --env "$1" --episodes "$3" --seeds 5 \
      --out "runs/plants/$2/$algo-llr" --force --quiet
  done
}
train cartpole/swingup cartpole-swingup 600
train dm_control:cartpole/balance dm_control-cartpole-balance 200
train dm_control:pendulum/swingup dm_control-pendulum-swingup 200
