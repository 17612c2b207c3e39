#!/usr/bin/env bash
# The configurations of the authors' example programs, run with mlac (about 5 minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/../.."
mlac train --algo mlac --approx llr --config runs/libacrl/mlac_llr.toml --seeds 10 --out runs/libacrl/mlac_llr --quiet --force
mlac train --algo sac --approx llr --config runs/libacrl/sac_llr.toml --seeds 10 --out runs/libacrl/sac_llr --quiet --force
mlac train --algo sac --approx rbf --config runs/libacrl/sac_rbf.toml --seeds 30 --out runs/libacrl/sac_rbf --quiet --force
