"""Helpers shared by the tests (``tests/`` is on ``sys.path``: ``pythonpath`` in pyproject)."""

import atexit
import base64
import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from pipeline.arena.layout import LayoutError
from pipeline.core.config import CONF_DIR
from pipeline.core.timings import is_timing
from pipeline.runtime.schema import register

ARENA_IDS = ["urf/Obstacles-v0", "urf/WallHole-v0", "urf/Corridor-v0", "urf/Open-v0"]


def random_free_poses(env, rng: np.random.Generator, n: int):
    """Yield (pose, observation) for ``n`` random collision-free poses inside the boundary."""
    xmin, ymin, xmax, ymax = env.layout.boundary
    found = 0
    while found < n:
        pose = (rng.uniform(xmin, xmax), rng.uniform(ymin, ymax), rng.uniform(-np.pi, np.pi))
        try:
            obs, _ = env.reset(options={"pose": pose})
        except LayoutError:
            continue
        found += 1
        yield pose, obs


#: A DQN that trains in seconds (any stage composing ``conf/agent/dqn.yaml``).
TINY_DQN = [
    "agent=dqn",
    "agent.total_steps=2048",
    "agent.network.hidden=[32,32]",
    "agent.buffer.size=10000",
    "agent.buffer.batch_size=64",
    "agent.buffer.warmup_frames=256",
    "agent.collector.ticks_per_batch=8",
    "agent.collector.epsilon_frames=1024",
    "agent.log_every_steps=512",
    "agent.checkpoint.every_steps=0",
]


def compose_config(*overrides: str, config_name: str = "config"):
    """A stage's Hydra config (``conf/<config_name>.yaml``) with ``overrides``, as it sees it."""
    register()  # as every stage main does before Hydra composes its config
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return compose(config_name, overrides=list(overrides))


TRAIN_OUTPUTS = (
    "metrics.json",
    "timings.json",
    "learning_curve.csv",
    "timings.csv",
    "learning_curve.png",
    "arena.png",
)
TRAIN_METRICS = (
    "eval/success_rate",
    "eval/mean_return",
    "eval/mean_steps",
    "train/steps",
    "train/wall_s",
    "perf/steps_per_s",
)


def check_train_outputs(out: Path, metrics: dict, model: str, keys: tuple = ()) -> dict:
    """Assert the train stage wrote every artefact (``model``: the agent's own) and metric.

    Returns the saved metrics: ``metrics.json`` with ``timings.json``, where the wall times
    and speeds are (:mod:`pipeline.core.timings`).
    """
    for name in (model, *TRAIN_OUTPUTS, "trajectories.png"):
        assert (out / name).stat().st_size > 0, name
    results = json.loads((out / "metrics.json").read_text())
    assert not any(is_timing(key) for key in results)
    saved = {**results, **json.loads((out / "timings.json").read_text())}
    assert saved == pytest.approx(metrics)
    for key in (*TRAIN_METRICS, *keys):
        assert key in saved, key
    return saved


def run_module(
    module: str, *args: str, cwd: Path, timeout: float = 300
) -> subprocess.CompletedProcess:
    """``python -m <module> <args>`` of this checkout in ``cwd``, its output captured as text."""
    return subprocess.run(
        [sys.executable, "-m", module, *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
    )


_FORK_SERVERS: dict[str, subprocess.Popen] = {}


def run_forked(
    module: str, *args: str, cwd: Path, env: dict[str, str] | None = None, timeout: float = 300
) -> subprocess.CompletedProcess:
    """:func:`run_module`'s result, from a fork of a process that has imported ``module``'s code.

    The child runs ``module`` as ``python -m`` does, in ``cwd``, with ``env`` (default: this
    environment and this checkout on ``PYTHONPATH``), its stdin ``/dev/null``; the result is
    its exit status and all it wrote (tests/fork_server.py). It saves the seconds a fresh
    Python spends importing a stage, so many command lines that stop before any work take
    one start-up. One server per ``module``, started on first use, ended with this process.
    """
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])} | (env or {})
    server = _FORK_SERVERS.get(module)
    if server is None or server.poll() is not None:
        server = _FORK_SERVERS[module] = subprocess.Popen(
            [sys.executable, str(Path(__file__).with_name("fork_server.py")), module],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
    request = {"args": list(args), "cwd": str(cwd), "env": env, "timeout": timeout}
    server.stdin.write(json.dumps(request) + "\n")
    server.stdin.flush()
    line = server.stdout.readline()
    assert line, f"the fork server of {module} ended (exit status {server.wait()})"
    done = json.loads(line)
    command = [sys.executable, "-m", module, *args]
    if done["timed_out"]:
        raise subprocess.TimeoutExpired(command, timeout, done["stdout"], done["stderr"])
    return subprocess.CompletedProcess(command, done["returncode"], done["stdout"], done["stderr"])


@atexit.register
def _stop_fork_servers() -> None:
    for server in _FORK_SERVERS.values():
        server.stdin.close()  # the server's stdin ends: it exits
        server.wait(timeout=30)


def config_group(group: str, option: str) -> dict:
    """One composed config group as a plain dict (defaults lists resolved)."""
    cfg = compose_config(f"{group}={option}")
    return OmegaConf.to_container(cfg[group], resolve=True)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop(proc: subprocess.Popen) -> None:
    """Stop a process started with ``start_new_session=True`` and its whole group."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


@contextmanager
def mlflow_servers(root: Path, *options: tuple[str, ...]) -> Iterator[list[int]]:
    """Real ``mlflow server`` processes on free 127.0.0.1 ports, one per ``options`` tuple.

    Server ``i`` keeps its runs in ``root/server<i>.db`` (copy a database there first to
    serve it), its artefacts in ``root/artifacts<i>`` and its log in ``root/server<i>.log``;
    it runs without MLflow's job runner (a dozen worker processes we do not use). They
    start together; yields their ports once each answers ``/health``, and stops each one's
    process group afterwards.
    """
    with ExitStack() as stack:
        started = []
        for i, extra in enumerate(options):
            port = free_port()
            log = stack.enter_context((root / f"server{i}.log").open("wb"))
            command = [
                sys.executable, "-m", "mlflow", "server",
                "--backend-store-uri", f"sqlite:///{root / f'server{i}.db'}",
                "--artifacts-destination", str(root / f"artifacts{i}"),
                "--host", "127.0.0.1", "--port", str(port), "--workers", "1", *extra,
            ]  # fmt: skip
            proc = subprocess.Popen(
                command,
                cwd=root,
                env={**os.environ, "MLFLOW_SERVER_ENABLE_JOB_EXECUTION": "false"},
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
            stack.callback(stop, proc)
            started.append((proc, port, root / f"server{i}.log"))
        deadline = time.monotonic() + 90
        for proc, port, log_path in started:
            while True:
                assert proc.poll() is None, log_path.read_text()[-3000:]
                assert time.monotonic() < deadline, "mlflow server did not answer in 90 s"
                try:
                    with urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=2):
                        break
                except OSError:
                    time.sleep(0.25)
        yield [port for _, port, _ in started]


class Chromium:
    """A headless Chromium that a test drives: DevTools protocol over a pipe (fds 3 and 4).

    ``chromium --dump-dom`` only loads a page; this one also clicks (``js``) and waits
    (``wait_for``) before it reads the DOM (``dom``) or saves a screenshot (``screenshot``).
    A fresh profile each time; ``close`` stops the browser and removes it.
    """

    def __init__(self, executable: str, profile: Path, size: tuple[int, int] = (1400, 900)):
        to_child, from_parent = os.pipe()
        from_child, to_parent = os.pipe()

        def pipe_fds() -> None:  # in the child: its DevTools pipe is fds 3 (in) and 4 (out)
            os.dup2(to_child, 3)
            os.dup2(to_parent, 4)

        self.proc = subprocess.Popen(
            [executable, "--headless", "--no-sandbox", "--disable-gpu",
             f"--window-size={size[0]},{size[1]}", f"--user-data-dir={profile}",
             "--remote-debugging-pipe", "about:blank"],
            preexec_fn=pipe_fds, pass_fds=(3, 4), start_new_session=True,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        os.close(to_child)
        os.close(to_parent)
        self._out = os.fdopen(from_parent, "wb", buffering=0)
        self._in = os.fdopen(from_child, "rb", buffering=0)
        self._buffer, self._id = b"", 0
        (page,) = [t for t in self.call("Target.getTargets")["targetInfos"] if t["type"] == "page"]
        attached = self.call("Target.attachToTarget", targetId=page["targetId"], flatten=True)
        self._session = attached["sessionId"]

    def call(self, method: str, session: str | None = None, **params) -> dict:
        """One DevTools command (on the page's session if ``session``); its result."""
        self._id += 1
        message = {"id": self._id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        self._out.write(json.dumps(message).encode() + b"\0")
        while True:
            while b"\0" not in self._buffer:
                chunk = self._in.read(1 << 16)
                assert chunk, "chromium closed its DevTools pipe"
                self._buffer += chunk
            raw, self._buffer = self._buffer.split(b"\0", 1)
            reply = json.loads(raw)
            if reply.get("id") == self._id:
                assert "error" not in reply, f"{method}: {reply['error']}"
                return reply["result"]

    def goto(self, url: str) -> None:
        self.call("Page.navigate", self._session, url=url)

    def js(self, expression: str):
        """The value of a JavaScript expression in the page (asserts it did not throw)."""
        done = self.call(
            "Runtime.evaluate", self._session, expression=expression, returnByValue=True
        )
        assert "exceptionDetails" not in done, f"{expression}: {done['exceptionDetails']}"
        return done["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 90) -> None:
        """Wait until ``expression`` is truthy in the page (asserts within ``timeout`` s)."""
        deadline = time.monotonic() + timeout
        while not self.js(expression):
            assert time.monotonic() < deadline, f"the page never got to: {expression}"
            time.sleep(0.5)

    def dom(self) -> str:
        return self.js("document.documentElement.outerHTML")

    def screenshot(self, path: Path) -> None:
        shot = self.call("Page.captureScreenshot", self._session, format="png")
        path.write_bytes(base64.b64decode(shot["data"]))

    def close(self) -> None:
        self._out.close()
        self._in.close()
        stop(self.proc)
