#!/usr/bin/env bash
# Rewrites the stores tests/test_store_upgrade.py upgrades: mlflow.db.gz and optuna.db.gz, written
# by adapt at commit ad9ae7e (the last before the current stack, stack36) with its pins:
# Optuna 2.10.1, SQLAlchemy 1.4.54, MLflow 3.16.1, hydra-core 1.3.8, hydra-optuna-sweeper 1.3.0
# (`pip install -e '.[dev]'` in a checkout of ad9ae7e), and expected.json, what that stack read
# of them (snapshot.py).
#
#   tests/data/old_stores/make_old_stores.sh OLD_PYTHON
#
# OLD_PYTHON: the python of a venv with those pins (here: /work/main/.venv/bin/python). The runs'
# artifacts are not kept (the stores name a temporary folder as their artifact location).
set -euo pipefail
OLD_PYTHON=${1:?usage: $0 OLD_PYTHON (a venv with the pins of commit ad9ae7e)}
OLD_COMMIT=ad9ae7ec4b84fd3bc677c67f1bc0a4b592ebfdf2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/src" "$work/home"
git -C "$(git -C "$here/../../.." rev-parse --show-toplevel)" archive "$OLD_COMMIT" | tar -x -C "$work/src"
export PYTHONPATH=$work/src ADAPT_HOME=$work/home MLFLOW_DISABLE_TELEMETRY=true
unset MLFLOW_TRACKING_URI ADAPT_SWEEP_STORAGE
"$OLD_PYTHON" - "$work/src" <<'PY'
import sys
from pathlib import Path
import adapt, mlflow, optuna, sqlalchemy
assert Path(adapt.__file__).is_relative_to(sys.argv[1]), adapt.__file__
found = (optuna.__version__, sqlalchemy.__version__, mlflow.__version__)
assert found == ("2.10.1", "1.4.54", "3.16.1"), found
PY
cd "$ADAPT_HOME"
# one training run (Deep Sea N=3, 3000 steps, seed 0)
"$OLD_PYTHON" -m adapt.train env=deepsea n=3 total_timesteps=3000 seed=0 progress=false \
  experiment_name=old-train "hydra.run.dir=$work/run"
# a two-trial sweep (its parent run, two trial runs; the Optuna study in optuna.db)
"$OLD_PYTHON" -m adapt.train --multirun experiment=fig4_15 n=3 total_timesteps=3000 \
  'algorithm.batch_size=int(interval(100,1000))' 'algorithm.epochs=int(interval(1,10))' \
  hydra.sweeper.n_trials=2 sweep.seeds=1 experiment_name=old-sweep "hydra.sweep.dir=$work/multirun"
"$OLD_PYTHON" "$here/snapshot.py" "$ADAPT_HOME" > "$here/expected.json"
for db in mlflow.db optuna.db; do
  "$OLD_PYTHON" -c "import sqlite3, sys; sqlite3.connect(sys.argv[1]).execute('VACUUM')" "$db"
  gzip -9n < "$db" > "$here/$db.gz"
done
ls -l "$here"
