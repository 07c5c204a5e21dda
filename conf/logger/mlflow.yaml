# The run in a local MLflow store, no server: the composed config as params, train.csv's
# columns as metrics by episode, the mean test cost per policy and test set, and eval.parquet,
# best.pt and episode.rrd as artifacts (docs/tracking.md). Needs the extra: pip install -e '.[tracking]'.
# Its keys, their defaults and ranges: heural/agent/settings.py MLflow.
defaults:
  - /schema/logger/mlflow@_here_
  - _self_

name: mlflow
tracking_uri: sqlite:///runs/mlruns/mlflow.db
experiment: null
