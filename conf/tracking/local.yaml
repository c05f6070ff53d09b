# MLflow tracking (pipeline/tracking/, docs/tracking.md): one run per training job.
# Default: a SQLite file in the directory you run from (the repository root), artefacts
# beside it in mlruns/; nothing to start. A server instead: tracking.uri=http://127.0.0.1:5000
enabled: true
uri: ${oc.env:MLFLOW_TRACKING_URI,sqlite:///mlflow.db}   # MLflow's own variable wins if set
experiment: ${oc.select:study.name,urf-study}   # the study's name once there is one
sweep_id: null          # runs sharing it are grouped under one parent; null: the Hydra sweep dir
