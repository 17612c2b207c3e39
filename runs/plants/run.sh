#!/usr/bin/env bash
# The committed runs of runs/plants/: MLAC-LLR and SAC-LLR, 5 seeds each (0-4), with the
# presets carried over to each environment (mlac.defaults, "ALGO-llr"), and where that falls
# short with the hand-tuned TOML files beside this script ("ALGO-llr-tuned").  Then the table
# and figures:  python benchmarks/plants.py
set -euo pipefail
cd "$(dirname "$0")/../.."
train() {  # ENV FOLDER EPISODES [TUNED_EPISODES]
  for algo in mlac sac; do
    mlac train --algo "$algo" --approx llr --env "$1" --episodes "$3" --seeds 5 \
      --out "runs/plants/$2/$algo-llr" --force --quiet
    if [ -n "${4:-}" ]; then
      mlac train --algo "$algo" --approx llr --env "$1" --episodes "$4" --seeds 5 \
        --config "runs/plants/$2-$algo.toml" --out "runs/plants/$2/$algo-llr-tuned" \
        --force --quiet
    fi
  done
}
train cartpole/swingup cartpole-swingup 600 600
train dm_control:cartpole/balance dm_control-cartpole-balance 100 600
train dm_control:pendulum/swingup dm_control-pendulum-swingup 600
