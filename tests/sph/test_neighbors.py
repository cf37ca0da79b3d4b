"""Cell-list neighbour search against brute force, on cpu (f32, f64) and vulkan (f32), 1D to 3D."""

import numpy as np
import pytest
import taichi as ti
from conftest import use_backend

from laserdrop.errors import BackendError, PhysicsError
from laserdrop.sph.neighbors import NeighborList

CAPACITY = 2048
MAX_NB = 160
N_BY_DIM = {1: 500, 2: 1200, 3: 2000}
TIE = 1e-5  # pairs this close (relative) to the cut radius may go either way in f32

_cache: dict = {}


def _setup(arch: str, precision: str, dim: int, capacity: int = CAPACITY, max_neighbors: int = MAX_NB,
           max_cells: int | None = None):
    """Backend plus a (NeighborList, x, r) triple, reused while the backend stays the same."""
    b = use_backend(arch, precision)
    if _cache.get("backend") is not b:  # a backend switch resets Taichi: old fields are gone
        _cache.clear()
        _cache["backend"] = b
    key = (dim, capacity, max_neighbors, max_cells)
    if key not in _cache:
        x = ti.Vector.field(dim, float, capacity)
        r = ti.field(float, capacity)
        _cache[key] = (NeighborList(dim, capacity, max_neighbors, max_cells), x, r)
    return _cache[key]


def _load(x, r, pos: np.ndarray, rad: np.ndarray, precision: str) -> tuple[np.ndarray, np.ndarray]:
    """Write the first n entries (NaN behind them: must be ignored); return them as stored, in f64."""
    dt = np.float32 if precision == "f32" else np.float64
    cap, dim = x.shape[0], pos.shape[1]
    xp = np.full((cap, dim), np.nan, dt)
    rp = np.full(cap, np.nan, dt)
    xp[: len(pos)] = pos
    rp[: len(rad)] = rad
    x.from_numpy(xp)
    r.from_numpy(rp)
    return xp[: len(pos)].astype(np.float64), rp[: len(rad)].astype(np.float64)


def _random_points(dim: int, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    pos = rng.random((n, dim)) * 2.0e-5 - 1.0e-5  # metres, around 0
    target = {1: 12, 2: 25, 3: 40}[dim]  # rough mean neighbour count
    vol = 2.0e-5**dim / n
    unit = {1: 2.0, 2: np.pi, 3: 4.0 / 3.0 * np.pi}[dim]
    r0 = (target * vol / unit) ** (1.0 / dim)
    rad = r0 * rng.uniform(0.6, 1.4, n)  # variable support radii
    return pos, rad


def _brute(pos: np.ndarray, rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pair matrix (float64) and the matrix of near-ties that may go either way."""
    d = np.sqrt(((pos[:, None, :] - pos[None, :, :]) ** 2).sum(-1))
    rc = 0.5 * (rad[:, None] + rad[None, :])
    inside = d < rc
    np.fill_diagonal(inside, False)
    return inside, np.abs(d - rc) <= TIE * rc


def _lists(nl: NeighborList) -> tuple[np.ndarray, np.ndarray]:
    n = nl.n
    return nl.count.to_numpy()[:n], nl.nbr.to_numpy()[:n]


def _pair_matrix(count: np.ndarray, nbr: np.ndarray) -> np.ndarray:
    n = len(count)
    rows = np.repeat(np.arange(n), count)
    cols = np.concatenate([nbr[i, : count[i]] for i in range(n)])
    g = np.zeros((n, n), bool)
    g[rows, cols] = True
    assert g.sum() == count.sum(), "duplicate entries in a neighbour list"
    return g


def _check(nl: NeighborList, pos: np.ndarray, rad: np.ndarray) -> np.ndarray:
    """The list equals brute force up to near-ties, is symmetric, ordered, and order() is a permutation."""
    n = len(pos)
    count, nbr = _lists(nl)
    g = _pair_matrix(count, nbr)
    inside, tie = _brute(pos, rad)
    wrong = (g != inside) & ~tie
    assert not wrong.any(), f"{wrong.sum()} pairs differ from brute force, e.g. {np.argwhere(wrong)[:3]}"
    assert (g == g.T).all(), "neighbour list is not symmetric"
    assert nl.pairs() == count.sum()
    order = nl.order()
    assert np.array_equal(np.sort(order), np.arange(n))
    # fixed order: by cell (rows of cells in a fixed order), then ascending index inside a cell
    cell = nl.cell_of.to_numpy()[:n].astype(np.int64)
    assert np.all(np.diff(cell[order]) >= 0)
    for i in range(0, n, 7):
        j = nbr[i, : count[i]]
        assert np.all(np.diff(cell[j] * n + j) > 0)
    return g


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_matches_brute_force(arch, precision, dim):
    if arch == "vulkan" and precision == "f64":  # no 64-bit pow in Vulkan shaders: refused up front
        with pytest.raises(BackendError, match="precision='f64' is not supported by arch='vulkan'"):
            use_backend(arch, precision)
        return
    nl, x, r = _setup(arch, precision, dim)
    pos, rad = _random_points(dim, N_BY_DIM[dim], seed=dim)
    pos, rad = _load(x, r, pos, rad, precision)
    nl.build(x, r, len(pos))
    g = _check(nl, pos, rad)
    assert 0.5 * {1: 12, 2: 25, 3: 40}[dim] < g.sum(1).mean() < 2.0 * {1: 12, 2: 25, 3: 40}[dim]


def test_overflow_raises_clear_error():
    nl, x, r = _setup("cpu", "f64", 2, max_neighbors=10)
    pos, rad = _random_points(2, 400, seed=3)
    pos, rad = _load(x, r, pos, rad, "f64")
    inside, _ = _brute(pos, rad)
    worst = int(inside.sum(1).argmax())
    most = int(inside.sum(1).max())
    with pytest.raises(PhysicsError) as err:
        nl.build(x, r, len(pos))
    msg = str(err.value)
    assert "\n" not in msg
    assert f"particle {worst} has {most} neighbours" in msg
    assert "max_neighbors=10" in msg and "raise scheme.max_neighbors" in msg
    count, _ = _lists(nl)
    assert count.max() == 10  # clipped


def test_small_and_degenerate_sets():
    nl, x, r = _setup("cpu", "f64", 3)
    cases = [
        np.zeros((1, 3)),  # one particle
        np.zeros((3, 3)),  # coincident particles: all neighbours of each other
        np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]),  # flat along one axis
    ]
    for pos in cases:
        p, rad = _load(x, r, pos, np.full(len(pos), 1.5), "f64")
        nl.build(x, r, len(p))
        _check(nl, p, rad)
    p, rad = _load(x, r, np.zeros((3, 3)), np.zeros(3), "f64")  # zero support: nobody
    nl.build(x, r, 3)
    assert nl.pairs() == 0
    nl.build(x, r, 0)
    assert nl.pairs() == 0 and len(nl.order()) == 0


def test_non_finite_positions_raise():
    nl, x, r = _setup("cpu", "f32", 2)
    pos, rad = _random_points(2, 300, seed=5)
    pos[17, 1] = np.nan
    _load(x, r, pos, rad, "f32")
    with pytest.raises(PhysicsError, match="NaN or infinite"):
        nl.build(x, r, len(pos))


def test_outliers_stay_within_cell_budget(arch):
    """A dense cluster plus far outliers: the cell size grows, memory does not; the list stays exact."""
    nl, x, r = _setup(arch, "f32", 3)
    rng = np.random.default_rng(7)
    cluster = rng.normal(0.0, 1.0e-6, (1500, 3))
    outliers = np.array([[1.0e-2, 0.0, 0.0], [-3.0e-3, 5.0e-3, 0.0], [0.0, 0.0, -8.0e-3],
                         [1.0e-2, 1.0e-2, 1.0e-2], [1.0e-2 + 2.0e-7, 1.0e-2, 1.0e-2]])
    pos = np.concatenate([cluster, outliers])
    rad = np.full(len(pos), 4.0e-7)
    pos, rad = _load(x, r, pos, rad, "f32")
    nl.build(x, r, len(pos))
    assert int(np.prod(nl.dims)) <= nl.max_cells
    assert nl.cell_size > 100 * rad.max()  # the grid budget made the cells large
    g = _check(nl, pos, rad)
    assert g[-1, -2] and g[-2, -1]  # the two close outliers see each other


def test_deterministic_and_same_on_cpu_and_vulkan():
    pos, rad = _random_points(3, 1500, seed=11)
    results = []
    for arch in ("vulkan", "cpu"):  # vulkan first: fewer backend switches in this file
        nl, x, r = _setup(arch, "f32", 3)
        _load(x, r, pos, rad, "f32")
        for _ in range(2):
            nl.build(x, r, len(pos))
            count, nbr = _lists(nl)
            results.append((arch, count, [nbr[i, : count[i]].copy() for i in range(len(count))], nl.order()))
    ref = results[0]
    for arch, count, rows, order in results[1:]:
        assert np.array_equal(count, ref[1]), arch
        assert all(np.array_equal(a, b) for a, b in zip(rows, ref[2], strict=True)), arch
        assert np.array_equal(order, ref[3]), arch


def test_loop_limiter_probe(arch):
    """The shader loop limiter (lavapipe: 65,535 iterations per invocation, all loops together)."""
    nl, _, _ = _setup(arch, "f32", 1)
    out = ti.field(ti.i32, 4)

    @ti.kernel
    def burn(m: ti.i32, probe: ti.i32):
        for i in range(256):
            k = 0
            for _ in range(m * (i // 255)):  # only the last invocation loops, m times
                k += 1
            if i == 0 or i == 255:
                out[2 * (i // 255)] = k
                out[2 * (i // 255) + 1] = ti.cast(nl._loop_cut(probe), ti.i32)

    burn(70000, 2)
    done0, cut0, done1, cut1 = out.to_numpy()
    assert done0 == 0 and cut0 == 0
    assert cut1 == (1 if done1 < 70000 else 0)
    if arch == "cpu":
        assert done1 == 70000
