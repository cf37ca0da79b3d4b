"""Cell-list neighbour search against brute force, on cpu (f32, f64) and vulkan (f32), 1D to 3D; the grid
computed on the device, the table layouts and the multi-level scan."""

import numpy as np
import pytest
import taichi as ti
from conftest import use_backend

from laserdrop import backend
from laserdrop.errors import BackendError, PhysicsError
from laserdrop.sph import cells, device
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


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_device_grid_is_the_host_grid_bit_for_bit(precision):
    """The grid is computed on the device now (no read of the bounds): the same cell size, 1 / s and
    dims as the host formulas (cells.reference), also where max_cells makes the cells grow."""
    dt = np.float32 if precision == "f32" else np.float64
    rng = np.random.default_rng(5)
    grown = 0
    for trial in range(12):
        max_cells = [None, 64, 500, 4096][trial % 4]
        nl, x, r = _setup("cpu", precision, 3, max_cells=max_cells)
        n = int(rng.integers(1, 1500))
        pos = rng.normal(0.0, 1e-5, (n, 3)) * rng.uniform(0.1, 10.0, 3)
        if trial % 3 == 0:
            pos[: 1 + trial // 3] *= 1e3  # far outliers
        rad = np.full(n, rng.uniform(1e-7, 5e-6))
        if trial == 5:
            rad[:] = 0.0  # zero support: the cell size falls back on the extent
        pos, rad = _load(x, r, pos, rad, precision)
        nl.build(x, r, n)
        lo, hi = pos.min(axis=0), pos.max(axis=0)
        s, dims = cells.reference(hi - lo, float(rad.max()), precision == "f64", nl.max_cells)
        assert nl.dims == dims, trial
        assert nl.cell_size == float(dt(s)), trial
        assert float(nl._gf.to_numpy()[3]) == float(dt(1.0 / s)), trial
        assert np.array_equal(nl.origin, lo)
        grown += s > 1.01 * rad.max() > 0.0
        _check(nl, pos, rad)
    assert grown >= 3  # the growth of the cells (with its pow) was taken


def test_layouts_give_identical_lists():
    """nbr[i, k] with k fastest (cpu) or i fastest (GPU backends): the same counts and lists."""
    use_backend("cpu", "f64")
    pos, rad = _random_points(3, 1500, seed=13)
    got = []
    for layout in ("ij", "ji"):
        nl = NeighborList(3, 1600, MAX_NB, layout=layout)
        x = ti.Vector.field(3, float, 1600)
        r = ti.field(float, 1600)
        _load(x, r, pos, rad, "f64")
        nl.build(x, r, len(pos))
        assert nl.layout == layout
        got.append(_lists(nl))
    assert np.array_equal(got[0][0], got[1][0])
    for i in range(len(pos)):
        assert np.array_equal(got[0][1][i, : got[0][0][i]], got[1][1][i, : got[1][0][i]])
    with pytest.raises(ValueError, match="layout"):
        NeighborList(3, 10, 8, layout="kji")


def test_multi_level_scan_and_tree(monkeypatch):
    """GPU-sized leaves and blocks (several levels of the scan and of the bounds tree) on the cpu: the
    list equals brute force and the one of the cpu sizes, order included."""
    pos, rad = _random_points(3, 1800, seed=17)
    got = []
    for tun in (device.TUNING["cpu"], device.Tuning(16, 4, "ji")):
        monkeypatch.setitem(device.TUNING, "cpu", tun)
        use_backend("cpu", "f32")
        nl = NeighborList(3, 2000, MAX_NB, max_cells=3000)
        x = ti.Vector.field(3, float, 2000)
        r = ti.field(float, 2000)
        p, q = _load(x, r, pos, rad, "f32")
        nl.build(x, r, len(pos))
        _check(nl, p, q)
        got.append((*_lists(nl), nl.order()))
    assert len(cells.scan_levels(3000, 4)) == 5
    assert np.array_equal(got[0][0], got[1][0]) and np.array_equal(got[0][2], got[1][2])
    for i in range(len(pos)):
        assert np.array_equal(got[0][1][i, : got[0][0][i]], got[1][1][i, : got[1][0][i]])


def test_launch_reads_nothing_and_counts_the_extra_points():
    """launch(): no host read; the point count is n plus the device's extra count (clipped to its cap)."""
    nl, x, r = _setup("cpu", "f64", 2)
    pos, rad = _random_points(2, 600, seed=19)
    pos, rad = _load(x, r, pos, rad, "f64")
    extra = ti.field(ti.i32, 1)
    extra.from_numpy(np.array([250], dtype=np.int32))
    reads = backend.host_reads()
    nl.launch(x, r, 400, 400, extra, 200)
    assert backend.host_reads() == reads
    st = nl.status.to_numpy()
    nl.check(st)
    assert nl.n_points == 600
    g = _check_rows(nl, pos, rad)
    assert g.shape == (400, 600)


def _check_rows(nl: NeighborList, pos: np.ndarray, rad: np.ndarray) -> np.ndarray:
    """Lists of the first nl.n particles among all nl.n_points: brute force up to near-ties."""
    count, nbr = _lists(nl)
    g = np.zeros((nl.n, nl.n_points), bool)
    for i in range(nl.n):
        g[i, nbr[i, : count[i]]] = True
    inside, tie = _brute(pos[: nl.n_points], rad[: nl.n_points])
    assert not ((g != inside[: nl.n]) & ~tie[: nl.n]).any()
    return g
