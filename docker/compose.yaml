# A Ray cluster (head + workers) and an MLflow server, and the pipeline pointed at them by
# config (parallel.address, tracking.uri). From the repository root:
#   export RAY_AUTH_TOKEN=$(openssl rand -hex 32)     # Ray's token auth: one shared token
#   docker compose -f docker/compose.yaml up --build --scale ray-worker=2
# Then the sweep of the `urf` service runs its jobs' arena workers on the cluster and logs to
# the server (UI: http://localhost:5000); the whole study instead:
#   docker compose -f docker/compose.yaml run --rm urf dvc repro
# (tracking.uri of conf/tracking/local.yaml reads MLFLOW_TRACKING_URI, set below).
# Published ports listen on 127.0.0.1 only: neither the MLflow server nor the Ray Jobs API
# (8265, which runs code) may face the network by default. docs/running.md: how to open them.
name: urf-pipeline

x-image: &image
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: urf-pipeline:latest

# Ray 2.61 requires a token of every node and driver (token auth is its default mode), and
# each container would otherwise have its own: the head, the workers and the pipeline get
# the one the user exports (compose refuses to start without it).
x-ray-auth: &ray-auth
  RAY_AUTH_MODE: token
  RAY_AUTH_TOKEN: "${RAY_AUTH_TOKEN:?set RAY_AUTH_TOKEN, the Ray cluster's shared token: export RAY_AUTH_TOKEN=`openssl rand -hex 32`}"

services:
  mlflow:
    <<: *image
    # MLflow 3 answers 403 to API calls whose Host it does not allow (by default localhost
    # and private IPs): the pipeline reaches it as mlflow:5000, a browser as localhost.
    command: >-
      mlflow server --host 0.0.0.0 --port 5000
      --allowed-hosts mlflow:*,localhost:*,127.0.0.1:*
      --backend-store-uri sqlite:////home/urf/mlflow/mlflow.db
      --artifacts-destination /home/urf/mlflow/artifacts
    ports:
      - "127.0.0.1:5000:5000"
    volumes:
      - mlflow-data:/home/urf/mlflow
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://localhost:5000/health')"]
      interval: 10s
      retries: 6

  ray-head:
    <<: *image
    command: ray start --head --port=6379 --dashboard-host=0.0.0.0 --num-cpus=0 --block
    environment: *ray-auth
    ports:
      - "127.0.0.1:8265:8265"
    shm_size: 2gb

  ray-worker:
    <<: *image
    command: ray start --address=ray-head:6379 --block
    environment: *ray-auth
    depends_on:
      - ray-head
    shm_size: 2gb

  urf:
    <<: *image
    # The paper's sweep (conf/experiment/paper.yaml): 3 arenas x 3 seeds, each job with 4
    # Ray arena workers on the cluster, every run logged to the MLflow server.
    command: >-
      python -m pipeline.stages.train --multirun experiment=paper parallel=ray
      parallel.workers=4 parallel.address=ray-head:6379 tracking.uri=http://mlflow:5000
    environment:
      <<: *ray-auth
      MLFLOW_TRACKING_URI: http://mlflow:5000
    depends_on:
      ray-head:
        condition: service_started
      ray-worker:
        condition: service_started
      mlflow:
        condition: service_healthy
    volumes:                 # the sweep's jobs write multirun/<date>/<job>/train/...
      - ../multirun:/home/urf/urf-pipeline/multirun
      - ../artifacts:/home/urf/urf-pipeline/artifacts
      - ../reports:/home/urf/urf-pipeline/reports

volumes:
  mlflow-data:
