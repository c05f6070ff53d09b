# urf-pipeline on CPU: the whole study (`dvc repro`, the default command), one stage, a sweep,
# or a Ray head/worker and the MLflow server of docker/compose.yaml. Build from the repo root:
#   docker build -f docker/Dockerfile -t urf-pipeline .
FROM python:3.11-slim-bookworm

# git: DVC and the runs' git_commit tag; libgl1/libglib2.0-0: PyBullet's wheel links them.
# Debian's slim images update these in place, so they are not pinned (hadolint DL3008).
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends git libgl1 libglib2.0-0 \
    && rm -rf /var/lib/apt/lists/*

ENV PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PYTHONUNBUFFERED=1 \
    MPLBACKEND=Agg

RUN useradd --create-home --uid 1000 urf
WORKDIR /home/urf/urf-pipeline

# Dependencies first (a layer that survives code edits); torch's CPU wheel, not the CUDA one.
COPY --chown=urf:urf pyproject.toml README.md ./
COPY --chown=urf:urf pipeline/__init__.py pipeline/__init__.py
RUN pip install --extra-index-url https://download.pytorch.org/whl/cpu torch==2.13.0 \
    && pip install --extra-index-url https://download.pytorch.org/whl/cpu -e . \
    && chown -R urf:urf /home/urf

# The project itself: the DVC study needs the git repository, conf/, dvc.yaml and .dvc/.
COPY --chown=urf:urf . .
USER 1000:1000
RUN git config --global --add safe.directory /home/urf/urf-pipeline

# 6379: Ray head (GCS), 8265: Ray dashboard, 5000: MLflow server.
EXPOSE 6379 8265 5000
CMD ["dvc", "repro"]
