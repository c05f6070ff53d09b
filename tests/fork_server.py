"""``python tests/fork_server.py MODULE``: runs ``python -m MODULE ...`` command lines in forks.

The server imports what ``MODULE`` imports (the slow part of a stage's start-up: Hydra,
PyBullet, the pipeline), then reads requests from stdin, one JSON object a line:
``{"args": [...], "cwd": "...", "env": {...}, "timeout": seconds}``. For each, it forks a
child that becomes ``python -m MODULE ARGS`` in ``cwd`` with environment ``env``: its stdin
is ``/dev/null``, its stdout and stderr are pipes, and ``MODULE`` runs as ``__main__`` with
``runpy``, as ``python -m`` runs it; the child then ends as that interpreter would (a
``SystemExit``'s message on stderr, a traceback, atexit handlers). The server reads both
pipes to their end (as ``subprocess.run`` does: every process that holds them has ended,
e.g. a tracker) and writes one JSON line to stdout: ``{"returncode": ..., "stdout": ...,
"stderr": ...}`` (``"timed_out": true`` too if the child ran beyond its timeout: then it
was killed).

It is a test helper (:func:`support.run_forked`); stdin's end stops it.
"""

import ctypes
import importlib
import json
import os
import runpy
import selectors
import signal
import sys
import threading
import time


def drain(out_fd: int, err_fd: int, deadline: float) -> tuple[bytes, bytes, bool]:
    """All written to the two pipes until every writer has closed them, or until ``deadline``.

    The third value: whether the deadline came first.
    """
    chunks = {out_fd: [], err_fd: []}
    with selectors.DefaultSelector() as sel:
        for fd in chunks:
            sel.register(fd, selectors.EVENT_READ)
        while sel.get_map():
            ready = sel.select(timeout=max(0.0, deadline - time.monotonic()))
            if not ready:
                break
            for key, _ in ready:
                data = os.read(key.fd, 1 << 16)
                if data:
                    chunks[key.fd].append(data)
                else:
                    sel.unregister(key.fd)
                    os.close(key.fd)
        late = bool(sel.get_map())
        for fd in list(sel.get_map()):
            sel.unregister(fd)
            os.close(fd)
    return b"".join(chunks[out_fd]), b"".join(chunks[err_fd]), late


module = sys.argv[1]
replies = os.fdopen(os.dup(1), "w")
os.dup2(2, 1)  # what the imports print (PyBullet's build time) is not a reply
importlib.import_module(module)
# as after `python -m MODULE`: its dependencies are imported, the module itself is not
del sys.modules[module]
parent, _, name = module.rpartition(".")
if parent:
    delattr(sys.modules[parent], name)
assert threading.active_count() == 1, "importing the module started threads: no fork"
sys.stdout.flush()
sys.stderr.flush()
ctypes.CDLL(None).fflush(None)  # nothing C's stdio holds is left for a child to write
while True:
    line = sys.stdin.readline()
    if not line:
        os._exit(0)
    request = json.loads(line)
    out_r, out_w = os.pipe()
    err_r, err_w = os.pipe()
    pid = os.fork()
    if pid == 0:
        break  # the child: below
    os.close(out_w)
    os.close(err_w)
    out, err, late = drain(out_r, err_r, time.monotonic() + request["timeout"])
    if late:
        os.kill(pid, signal.SIGKILL)
    _, status = os.waitpid(pid, 0)
    reply = {
        "returncode": os.waitstatus_to_exitcode(status),
        "stdout": out.decode(errors="replace"),
        "stderr": err.decode(errors="replace"),
        "timed_out": late,
    }
    replies.write(json.dumps(reply) + "\n")
    replies.flush()

# The child: `python -m MODULE ARGS` in cwd, with env.
replies.close()
devnull = os.open(os.devnull, os.O_RDONLY)
os.dup2(devnull, 0)
os.dup2(out_w, 1)
os.dup2(err_w, 2)
for fd in (devnull, out_r, out_w, err_r, err_w):
    os.close(fd)
os.chdir(request["cwd"])
os.environ.clear()
os.environ.update(request["env"])
sys.path[0] = os.getcwd()  # python -m puts the working directory first
sys.argv = [module, *request["args"]]
runpy.run_module(module, run_name="__main__", alter_sys=True)
