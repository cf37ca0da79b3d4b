"""The per-backend sizes, the report's float packing, the default precision per backend and the
cached kernel of riemann.evaluate."""

import numpy as np
import pytest
import taichi as ti
from conftest import use_backend, vulkan_available

from laserdrop import backend
from laserdrop.sph import device, riemann
from laserdrop.sph.eos import Tait
from laserdrop.sph.eos_funcs import TaitFuncs

VALUES = [0.0, -0.0, 1.0, -2.5e-11, 1.25e11, 3.0e-300, 1e30, -7.7e7, float("inf"), 2.0**-1074]


def test_tree_levels_end_in_one_and_loops_stay_short():
    for n in (1, 5, 64, 65, 1000, 2_000_000):
        for arch in backend.ARCHS:
            t = device.tuning(arch)
            lv = device.levels(n, t.leaf, t.block)
            assert lv[-1] == 1 and lv[0] * t.leaf >= n
            assert all(a <= b * t.block for a, b in zip(lv, lv[1:]))
            assert max(t.leaf, t.block) <= device.SERIAL_MAX
    assert device.offsets([5, 2, 1]) == [0, 5, 7]
    assert device.tuning("cpu").nbr_order == "ij" and device.tuning("cuda").nbr_order == "ji"


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_floats_travel_bit_for_bit_in_i32_words(precision):
    use_backend("cpu", precision)
    is64 = precision == "f64"
    w = device.words(is64)
    rec = ti.field(ti.i32, w * len(VALUES))
    src = ti.field(float, len(VALUES))
    dt = np.float64 if is64 else np.float32
    src.from_numpy(np.array(VALUES, dtype=dt))

    @ti.kernel
    def pack():
        for k in ti.static(range(len(VALUES))):
            device.put_float(rec, k * w, src[k], is64)

    pack()
    host = rec.to_numpy()
    for k, v in enumerate(VALUES):
        got = device.get_float(host, k * w, is64)
        assert np.array([got], dt).tobytes() == np.array([v], dt).tobytes(), v


def test_default_precision_per_backend():
    assert backend.DEFAULT_PRECISION == {"cpu": "f64", "vulkan": "f32", "cuda": "f32"}
    assert backend.init("cpu").precision == "f64"
    if vulkan_available():
        assert backend.init("vulkan").precision == "f32"
    backend.init("cpu", "f64")


def test_riemann_evaluate_compiles_once_per_solver_and_liquid():
    use_backend("cpu", "f64")
    eos = Tait(7300.0, 2000.0, 7.15, p_cut=-50e6)
    rows = np.array([[eos.density(1e10), 0.0, 1e10, eos.sound_speed(eos.density(1e10)),
                      eos.rho0, 0.0, 0.0, eos.c0]] * 3)
    a = riemann.evaluate("exact", TaitFuncs(eos), rows)
    kernel = riemann._evaluator("exact", TaitFuncs(eos))
    b = riemann.evaluate("exact", TaitFuncs(eos), np.concatenate([rows, rows]))  # another size, a new TaitFuncs
    assert riemann._evaluator("exact", TaitFuncs(eos)) is kernel
    assert np.array_equal(a, b[:3]) and a[0, 2] == pytest.approx(4.127e9, rel=1e-3)  # DESIGN's 10 GPa | 0 Pa
    other = Tait(7300.0, 2000.0, 7.15, p_cut=-1e9)
    assert riemann._evaluator("exact", TaitFuncs(other)) is not kernel
    assert riemann.evaluate("exact", TaitFuncs(eos), np.zeros((0, 8))).shape == (0, 5)
