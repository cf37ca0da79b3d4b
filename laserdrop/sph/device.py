"""What the passes choose per backend, and the packing of the small records the host reads.

Sizes (:class:`Tuning`, :func:`tuning`): a reduction or scan over ``n`` items is a tree (:func:`levels`):
each thread of the first level takes ``leaf`` consecutive items in a short serial loop, each thread of a
higher level ``block`` results of the level below, until one is left.  No float atomics, so a float sum
is the same on every run and thread count; min / max are exact in any order.  The cpu wants few,
long serial loops (2 cores; a thread per item costs more than it gains), a GPU many short ones (~1e5
threads in flight).  Every serial loop stays far below 65,535 iterations, where Mesa lavapipe stops
loops silently.  The neighbour table ``nbr[i, k]`` is laid out with k fastest on the cpu (one
particle's list is contiguous for its thread) and i fastest on a GPU (neighbouring threads read
neighbouring addresses: coalesced); the index ``nbr[i, k]`` and the list order are the same.

Records (:func:`put_float`, :func:`get_float`): what the host must know after a step lives in one
small i32 field, floats stored bit for bit (one word in f32, two in f64), so that one read brings it.
"""


from dataclasses import dataclass

import numpy as np
import taichi as ti

from .. import backend

SERIAL_MAX = 32768  # longest serial loop of fixed purpose (lavapipe cuts at 65,535 per invocation)


@dataclass(frozen=True)
class Tuning:
    """Per-backend sizes: ``leaf`` items per serial loop at the first level of a tree, ``block`` partial
    results per thread above it; ``nbr_order`` the memory order of ``nbr[i, k]`` ("ij": k fastest,
    "ji": i fastest)."""

    leaf: int
    block: int
    nbr_order: str


TUNING = {"cpu": Tuning(1024, 1024, "ij"), "cuda": Tuning(64, 64, "ji"), "vulkan": Tuning(64, 64, "ji")}


def tuning(arch: str | None = None) -> Tuning:
    """The sizes of ``arch`` (default: the running backend's)."""
    return TUNING[arch if arch is not None else backend.current().arch]


def levels(n: int, leaf: int, block: int) -> list[int]:
    """Partial results per level of a tree over ``n`` items: ceil(n / leaf), then / block until 1."""
    sizes = [max(1, -(-n // leaf))]
    while sizes[-1] > 1:
        sizes.append(-(-sizes[-1] // block))
    return sizes


def offsets(sizes: list[int]) -> list[int]:
    """Start of each level in one field holding all of them."""
    return [int(v) for v in np.concatenate([[0], np.cumsum(sizes)[:-1]])]


def words(is64: bool) -> int:
    """i32 words of one float."""
    return 2 if is64 else 1


@ti.func
def put_float(rec: ti.template(), k: ti.template(), v, is64: ti.template()):
    """Store the float ``v`` bit for bit in ``rec[k]`` (f64: ``rec[k]``, ``rec[k + 1]``, low word biased
    by -2^31 so that every cast stays in range)."""
    if ti.static(is64):
        b = ti.bit_cast(ti.cast(v, ti.f64), ti.i64)
        hi = b >> 32
        lo = b - (hi << 32)  # in [0, 2^32)
        rec[k] = ti.cast(lo - (ti.cast(1, ti.i64) << 31), ti.i32)
        rec[k + 1] = ti.cast(hi, ti.i32)
    else:
        rec[k] = ti.bit_cast(ti.cast(v, ti.f32), ti.i32)


def get_float(rec: np.ndarray, k: int, is64: bool) -> float:
    """The float stored by :func:`put_float` at word ``k`` of the host copy ``rec``."""
    if is64:
        lo = (int(rec[k]) + 2**31) & 0xFFFFFFFF
        bits = ((int(rec[k + 1]) & 0xFFFFFFFF) << 32) | lo
        return float(np.array([bits], dtype=np.uint64).view(np.float64)[0])
    return float(np.array([rec[k]], dtype=np.int32).view(np.float32)[0])
