"""A frame's trip to the output worker: pickled in one message (before stop 19) against the arrays sent
out of band (:func:`laserdrop.app.output_worker.send_message`), over a socket pair, received in a thread.

    python bench/frame_transfer.py        (the default droplet's and finer's frame sizes; min and median of 5)
"""

import socket
import threading
import time
from multiprocessing.connection import Connection

import numpy as np

from laserdrop.app.output_worker import recv_message, send_message

VECTORS = ("x", "velocity", "momentum")
FIELDS = ("x", "density", "pressure", "velocity", "volume", "mass", "momentum", "h", "sound_speed", "slip")


def trip(send, recv, msg) -> float:
    """Seconds from the first byte sent to the message received."""
    a, b = (Connection(s.detach()) for s in socket.socketpair())
    t0 = time.perf_counter()
    sender = threading.Thread(target=send, args=(a, msg))
    sender.start()
    recv(b)
    sender.join()
    dt = time.perf_counter() - t0
    a.close()
    b.close()
    return dt


def main() -> None:
    rng = np.random.default_rng(0)
    for n in (25064, 219920):
        fields = {k: rng.random((n, 3)) if k in VECTORS else rng.random(n) for k in FIELDS}
        size = sum(v.nbytes for v in fields.values()) / 2**20
        for name, send, recv in (("pickled, one message", lambda c, m: c.send(m), lambda c: c.recv()),
                                 ("arrays out of band", send_message, recv_message)):
            ts = sorted(trip(send, recv, ("frame", 1, 0.0, fields)) for _ in range(5))
            print(f"{n} particles ({size:.1f} MiB): {name}: {1e3 * ts[0]:.1f} ms (min of 5), median {1e3 * ts[2]:.1f}")


if __name__ == "__main__":
    main()
