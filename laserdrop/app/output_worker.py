"""The frame outputs of a run in a second process, while the stepping goes on (``output.background``).

Taichi holds the GIL while a kernel runs (a Python thread gets ~1% of its loop rate beside one), so
a thread cannot overlap the VTU files, the cavity measures and the images with the stepping; a
second process can.  :class:`Background` is one :class:`~laserdrop.app.outputs.Output` in the run's
process that stands for all the frame outputs (:func:`~laserdrop.app.outputs.frame_outputs`), which
live in the worker (:func:`serve`) and do there exactly what they do in the run's own process: the
files are the same, byte for byte.

* Frames are sent (the fields are copied through a socket, each array straight from its memory: no
  pickled copy of a frame in either process) and the stepping goes on; at most
  ``MAX_PENDING`` frames wait in the worker, then the run waits for it (memory stays bounded).
* A checkpoint asks for the outputs' state, which waits for the frames before it: the checkpoint
  never holds a state that the files on disk do not have yet.  ``finish`` waits for every frame.
* The worker ignores SIGINT and SIGTERM (the run's process checkpoints and then closes it) and ends
  when its socket closes, so it never outlives the run.
* An error in the worker stops its frame outputs; the run raises it at its next frame or at the
  end: a :class:`~laserdrop.errors.LaserdropError` or OSError as itself, anything else as RuntimeError
  with the worker's traceback.  The worker's warnings are raised again in the run's process, with
  their file and line (so they reach run.log).
"""

from __future__ import annotations

import builtins
import os
import pickle
import resource
import signal
import socket
import subprocess
import sys
import threading
import time
import traceback
import types
import warnings
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import LaserdropError, OutputError
from .outputs import Output, ProgressLine, frame_outputs, states_of

MAX_PENDING = 2  # frames the worker may be behind before the run waits for it
CHILD = "import sys; from laserdrop.app.output_worker import serve; serve(int(sys.argv[1]))"


def send_message(conn: Connection, msg: tuple) -> None:
    """Send ``msg`` with its numpy arrays out of band (pickle protocol 5): a small header, then each
    array's bytes from the array's own memory.  A plain ``send`` pickles a frame into one more copy of
    it (27 MB for the 220k particles of ``finer``) and the receiver unpickles it into another."""
    buffers: list[pickle.PickleBuffer] = []
    head = pickle.dumps(msg, protocol=5, buffer_callback=buffers.append)
    views = [b.raw() for b in buffers]
    conn.send((head, [v.nbytes for v in views]))
    for v in views:
        conn.send_bytes(v)


def recv_message(conn: Connection) -> Any:
    """Receive what :func:`send_message` sent; the arrays live in the buffers they were read into."""
    head, sizes = conn.recv()
    buffers = []
    for size in sizes:
        buf = bytearray(size)
        if size:
            conn.recv_bytes_into(buf)
        else:
            conn.recv_bytes()
        buffers.append(buf)
    return pickle.loads(head, buffers=buffers)


class Background(Output):
    """The frame outputs of ``cfg``, run by a worker process (started at once, so that its imports
    overlap the kernels' compilation)."""

    name = ""

    def __init__(self, cfg: dict[str, Any]):
        self.pending = 0
        self.busy = 0.0  # the worker's time on frames and finish [s]
        self.wait = 0.0  # the run's time waiting for the worker [s]
        self.states_in: dict[str, Any] = {}
        ours, theirs = socket.socketpair()
        main = threading.current_thread() is threading.main_thread()
        sigs = (signal.SIGINT, signal.SIGTERM)
        saved = {s: signal.signal(s, signal.SIG_IGN) for s in sigs} if main else {}
        try:  # an ignored signal stays ignored across exec: the worker never sees Ctrl-C
            self.proc = subprocess.Popen([sys.executable, "-c", CHILD, str(theirs.fileno())],
                                         pass_fds=[theirs.fileno()], close_fds=True)
        finally:
            for s, h in saved.items():
                signal.signal(s, h)
            theirs.close()
        self.conn = Connection(ours.detach())

    # ---- the Output hooks ---------------------------------------------------------------------
    def load_states(self, states: dict[str, Any]) -> None:
        self.states_in = dict(states)

    def start(self, run) -> None:
        """Set the worker's outputs up (it imports the renderers meanwhile: the run does not wait)."""
        view = {"dir": str(run.dir), "cfg": run.cfg, "scene": run.sim.scene, "initial": run.sim.initial}
        self._send("setup", view, self.states_in)
        self.pending += 1

    def frame(self, run, index, t, fields) -> None:
        self._collect(block=False)
        while self.pending >= MAX_PENDING:
            self._collect(block=True)
        self._send("frame", index, t, fields)
        self.pending += 1

    def states(self) -> dict[str, Any]:
        return self._call("states")

    def finish(self, run, fields) -> dict[str, Any]:
        out = self._call("finish", run.sim.t, fields)
        out.update({"output_worker_time": self.busy, "output_wait_time": self.wait})
        return out

    def close(self) -> None:
        """Let the worker write the frames it holds, then end it (also after an error)."""
        if self.proc.poll() is None:
            try:
                send_message(self.conn, ("close",))
            except OSError:  # it has ended already
                pass
            try:
                self.proc.wait()
            except BaseException:  # Ctrl-C while waiting: do not wait any more
                self.proc.kill()
                raise
        self.conn.close()

    # ---- messages -----------------------------------------------------------------------------
    def _send(self, *msg) -> None:
        try:
            send_message(self.conn, msg)
        except OSError as exc:
            raise self._died() from exc

    def _call(self, *msg) -> Any:
        self._send(*msg)
        self.pending += 1
        while True:
            result = self._collect(block=True)
            if self.pending == 0:
                return result

    def _collect(self, block: bool) -> Any:
        """Read one reply (``block``) or every one that is there; raise the worker's error."""
        result = None
        while self.pending and (block or self.conn.poll()):
            t0 = time.perf_counter()
            try:
                ok, value, busy, caught = recv_message(self.conn)
            except (EOFError, OSError) as exc:
                raise self._died() from exc
            self.wait += time.perf_counter() - t0 if block else 0.0
            self.pending -= 1
            self.busy += busy
            for category, text, filename, lineno in caught:
                warnings.warn_explicit(text, getattr(builtins, category, UserWarning), filename, lineno)
            if not ok:
                self.pending = 0
                raise value
            result = value
            block = False
        return result

    def _died(self) -> OutputError:
        try:
            code = self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:  # its socket broke but it still runs
            self.proc.kill()
            code = self.proc.wait()
        return OutputError(f"the output worker (pid {self.proc.pid}) ended with exit code {code} before the run "
                           f"did; the frames it had not written are missing from the run directory")


# ---- the worker ---------------------------------------------------------------------------------

def _portable(exc: BaseException) -> BaseException:
    """The error to raise in the run's process: laserdrop's own and OSError (a full disk: one line from
    the CLI) as they are, the rest as RuntimeError with the worker's traceback."""
    if isinstance(exc, (LaserdropError, OSError)):
        try:
            pickle.loads(pickle.dumps(exc))
            return exc
        except Exception:  # noqa: BLE001 - not portable: sent as text below
            pass
    text = "".join(traceback.format_exception(exc))
    return RuntimeError(f"the output worker failed:\n{text}")


class _Worker:
    """The frame outputs and the part of the run they read: its directory, scene, set-up and time."""

    def __init__(self):
        self.outputs: list[Output] = []
        self.run: Any = None

    def setup(self, view: dict[str, Any], states: dict[str, Any]) -> None:
        sim = types.SimpleNamespace(scene=view["scene"], initial=view["initial"], t=0.0)
        self.run = types.SimpleNamespace(dir=Path(view["dir"]), cfg=view["cfg"], sim=sim)
        self.outputs = frame_outputs(view["cfg"])
        for o in self.outputs:
            o.load_states(states)
        for o in self.outputs:
            o.start(self.run)

    def frame(self, index: int, t: float, fields: dict[str, np.ndarray]) -> None:
        for o in self.outputs:
            o.frame(self.run, index, t, fields)

    def states(self) -> dict[str, Any]:
        return states_of(self.outputs)

    def finish(self, t: float, fields: dict[str, np.ndarray]) -> dict[str, Any]:
        self.run.sim.t = t
        out: dict[str, Any] = {}
        for o in self.outputs:
            out.update(o.finish(self.run, fields))
        out["output_worker_peak_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kB on Linux
        return out

    def close(self) -> None:
        for o in self.outputs:
            o.close()


def serve(fd: int) -> None:
    """Main of the worker process: answer the run's messages on the socket ``fd`` until it closes."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    conn = Connection(fd)
    worker = _Worker()
    failed: BaseException | None = None
    while True:
        try:
            op, *args = recv_message(conn)
        except (EOFError, OSError):
            break
        if op == "close":
            break
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            ok, value = False, failed
            if failed is None:
                try:
                    ok, value = True, getattr(worker, op)(*args)
                except Exception as exc:
                    failed = value = _portable(exc)
        busy = time.perf_counter() - t0
        try:
            shown = [(w.category.__name__, str(w.message), w.filename, w.lineno) for w in caught]
            send_message(conn, (ok, value, busy, shown))
        except OSError:
            break
    try:
        worker.close()
    finally:
        conn.close()
        os._exit(0)  # the renderers' OpenGL contexts are released; skip the interpreter's teardown


def run_outputs(cfg: dict[str, Any], quiet: bool) -> list[Output]:
    """The outputs of a run of ``cfg``, in the order they are called: the progress line, then the
    frame outputs, in a worker process with ``output.background``."""
    out: list[Output] = [ProgressLine(cfg["time"]["end"], enabled=not quiet)]
    return out + ([Background(cfg)] if cfg["output"]["background"] else frame_outputs(cfg))
