"""``laserdrop bench`` keeps going past a case that fails, and says so in its tables."""

import numpy as np
import pytest
from conftest import use_backend

from laserdrop.app import bench, bench_report
from laserdrop.errors import PhysicsError


def test_a_failed_case_is_a_row_and_the_bench_goes_on(tmp_path, monkeypatch):
    use_backend("cpu", "f64")
    plan = {"counts": [100], "orders": ["godunov"], "riemann": ["exact", "acoustic"], "precisions": ["f64"],
            "presets": [], "steps": 0, "probes": [], "to_end": []}
    real = bench.tube_row

    def tube_row(n, order, riemann):
        if riemann == "exact":
            raise PhysicsError("invalid state at step 3, t=1e-09 s: particle 2 has density nan")
        return real(n, order, riemann)

    monkeypatch.setattr(bench, "tube_row", tube_row)
    rows, results = bench._cases(plan)
    assert [r["riemann"] for r in rows] == ["exact", "acoustic"]
    assert rows[0]["error_name"].startswith("FAILED: invalid state at step 3")
    assert np.isnan(rows[0]["wall_s"]) and np.isnan(rows[0]["error"])
    assert np.isfinite(rows[1]["error"]) and rows[1]["steps"] > 0
    assert list(results) == ["shock_tube_100/godunov/acoustic"]
    bench_report.write_report(tmp_path, rows, results, ["cpu"])
    assert "FAILED: invalid state at step 3" in (tmp_path / "bench.md").read_text()
    assert "FAILED" in (tmp_path / "bench.csv").read_text()
    assert (tmp_path / "speed_vs_error.png").stat().st_size > 0


@pytest.mark.slow
def test_implosion_rows_against_the_radial_reference(tmp_path):
    """The implosion's error falls with resolution, its rows name the measure, bench.md gives the order."""
    use_backend("cpu", "f64")
    rows, results = [], {}
    for res in (12.0, 20.0):
        row, rho = bench.implosion_row(2, res, 3.4e-9)
        rows.append(row)
        results[row["case"]] = rho
    coarse, fine = rows
    assert fine["particles"] > 2 * coarse["particles"] and fine["steps"] > coarse["steps"]
    assert 0.0 < fine["error"] < coarse["error"] < 0.2
    assert fine["error_name"].startswith("L1 pressure / ring jump vs radial reference")
    (line,) = bench_report.implosion_orders(rows)
    assert line.startswith("- implosion_2d cpu f64: order ") and float(line.split()[5]) > 0.3
    bench_report.write_report(tmp_path, rows, results, ["cpu"])
    assert (tmp_path / "speed_vs_error_implosion_2d.png").stat().st_size > 0
    assert "observed order" in (tmp_path / "bench.md").read_text()


def test_the_roofline_peak_is_read_off_the_cpu():
    assert bench_report.cpu_peak("flags\t: fpu sse2 avx avx2 fma\ncpu MHz\t: 2445.4\n") == ("AVX2", 4, 2445.4e6)
    assert bench_report.cpu_peak("flags : fpu avx avx2 avx512f\ncpu MHz : 2600.0\n")[:2] == ("AVX-512", 8)
    assert bench_report.cpu_peak("")[:2] == ("SSE2", 2)


def test_the_gpu_worker_keeps_failed_cases_and_compares_backends(tmp_path, monkeypatch):
    """bench/gpu.sh runs one case per process (app/bench_worker.py): a watchdog stop, a timeout (the shell's
    `failed`) are FAILED rows; the report compares cuda against the cpu at each one's default precision."""
    import json

    from laserdrop.app import bench_worker

    use_backend("cpu", "f64")

    def stopped(preset, steps):
        raise PhysicsError("invalid state at step 7, t=2e-09 s: particle 5 has density nan")

    monkeypatch.setattr(bench, "droplet_case", stopped)
    row = bench_worker.run_case(tmp_path, "cpu", "f64", "preset", ["coarse", "5"])
    assert row["case"] == "droplet_coarse_to_9ns" and row["error_name"].startswith("FAILED: invalid state at step 7")
    bench_worker._failed(tmp_path, "cuda", "f32", "timeout after 90 s", "big", ["10"])
    rho = np.linspace(7300.0, 7400.0, 40)
    for arch, prec, wall, r in (("cpu", "f64", 10.0, rho), ("cuda", "f32", 0.5, rho * (1 + 1e-6))):
        base = {"case": "droplet_finer_to_9ns", "arch": arch, "device": arch, "precision": prec, "particles": 40,
                "order": "muscl", "riemann": "adaptive", "steps": 9, "wall_s": wall, "error": float("nan"),
                "error_name": "", "host_reads_per_step": 1.0}
        path = tmp_path / "rows" / f"droplet_finer_to_9ns_{arch}_{prec}"
        path.with_suffix(".json").write_text(json.dumps(base))
        np.savez(path.with_suffix(".npz"), density=r, pressure=r)
    rows = bench_worker.report(tmp_path, ["cuda", "cpu"])
    assert len(rows) == 4
    md = (tmp_path / "bench.md").read_text()
    assert "FAILED: timeout after 90 s" in md and "FAILED: invalid state at step 7" in md
    (line,) = [ln for ln in (tmp_path / "backends.md").read_text().splitlines() if "droplet_finer" in ln]
    assert "| f64 vs f32 | cpu | 20.00 | 1.00e-06 |" in line
