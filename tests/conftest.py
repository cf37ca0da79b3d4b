"""Shared fixtures: Taichi backends.

Every Taichi test asks for a backend through ``ti_backend`` (or the ``arch`` parameter) so the
same test runs on cpu and on vulkan (Mesa lavapipe on a CPU machine).  On CI vulkan must be there:
with ``LASERDROP_REQUIRE_VULKAN=1`` a missing vulkan fails instead of skipping.
"""

from __future__ import annotations

import os

import pytest

from laserdrop import backend
from laserdrop.errors import BackendError

_vulkan_ok: bool | None = None


def vulkan_available() -> bool:
    global _vulkan_ok
    if _vulkan_ok is None:
        try:
            backend.init("vulkan", "f32")
            _vulkan_ok = True
        except BackendError:
            _vulkan_ok = False
    return _vulkan_ok


def use_backend(arch: str, precision: str = "f64", threads: int | None = None):
    """Start (or keep) a backend for a test; skip vulkan where it is missing (fail on CI)."""
    if arch == "vulkan" and not vulkan_available():
        if os.environ.get("LASERDROP_REQUIRE_VULKAN") == "1":
            pytest.fail("vulkan backend required (LASERDROP_REQUIRE_VULKAN=1) but not available")
        pytest.skip("vulkan backend not available (install mesa-vulkan-drivers libvulkan1)")
    return backend.init(arch, precision, threads=threads)


@pytest.fixture(params=["cpu", "vulkan"])
def arch(request) -> str:
    """Parametrise a test over the backends this machine has."""
    return request.param


# Long tests by node-id prefix: marked slow here, so that the daily tier (pytest -m "not slow") leaves
# them out like the ones marked @pytest.mark.slow in their own files; CI runs them all.
SLOW = (
    "tests/sph/test_scheme.py::test_pair_flux_is_antisymmetric_bitwise[",  # all but one case (below)
    "tests/sph/test_scheme.py::test_coincident_particles_give_finite_rates",
    "tests/sph/test_neighbors.py::test_matches_brute_force",
    "tests/sph/test_time_step.py::test_a_translating_droplet_takes_the_steps_of_one_at_rest",
    "tests/sph/test_riemann.py::test_adaptive_random_pairs_against_exact",
    "tests/sph/test_riemann.py::test_properties",
    "tests/scenes/test_implosion.py::test_cavitated_core_seen_past_an_empty_centre_bin",
    "tests/scenes/test_implosion.py::test_implosion_3d_and_expansion_against_the_radial_reference",
    "tests/scenes/test_shock_tube.py::test_error_falls_with_resolution",
    "tests/scenes/test_shock_tube.py::test_every_riemann_solver_runs_the_tube",
    "tests/scenes/test_shock_tube.py::test_tension_is_held_and_the_cavity_opens_at_its_exact_width",
    "tests/scenes/test_shock_tube.py::test_mirror_symmetry",
    "tests/scenes/test_shock_tube.py::test_vulkan_agrees_with_cpu_f32",
    "tests/scenes/test_shock_tube.py::test_dilute_cavitated_liquid_hitting_liquid_stays_positive",
    "tests/scenes/test_shock_tube.py::test_muscl_accurate_and_better_than_godunov",
    "tests/scenes/test_droplet.py::test_droplet_run_writes_timeline_probe_and_frames",
    "tests/scenes/test_droplet.py::test_f32_follows_f64",
    "tests/scenes/test_droplet.py::test_without_opengl_the_run_leaves_the_3d_views_out_with_a_warning",
    "tests/scenes/test_droplet.py::test_conservation_and_symmetry_about_z",
    "tests/scenes/test_droplet_analysis.py::test_pseudo_grid_droplet_at_rest_stays_at_rest",
    "tests/scenes/test_implosion.py::test_the_radial_reference_is_shared_by_resolutions_and_only_by_them",
    "tests/sph/test_neighbors.py::test_device_grid_is_the_host_grid_bit_for_bit",
    "tests/sph/test_neighbors.py::test_multi_level_scan_and_tree",
    "tests/sph/test_time_step.py::test_neighbour_errors_are_raised_from_the_report",
    "tests/sph/test_axisymmetric.py::test_small_axisymmetric_implosion_against_the_spherical_reference",
    "tests/sph/test_mirror.py::test_symmetric_run_outputs_show_the_whole_body",
    "tests/sph/test_mirror.py::test_implosion_quadrant_and_octant_equal_full",
    "tests/sph/test_mirror.py::test_ghost_slots_grow_and_the_step_is_redone",
    "tests/scenes/test_droplet_rz.py::test_axisymmetric_droplet_runs_and_conserves_mass",
    "tests/scenes/test_droplet_rz.py::test_a_ring_run_writes_revolved_frames_and_its_axial_momentum",
    "tests/analysis/test_hollow.py::test_emptied_into_a_shell_with_stray_particles",
    "tests/analysis/test_hollow.py::test_pinhole_in_the_shell",
    "tests/app/test_bench.py::test_a_failed_case_is_a_row_and_the_bench_goes_on",
    "tests/app/test_cli.py::test_run_writes_run_log_with_warnings_and_never_overwrites",
    "tests/app/test_scene_files.py::test_every_scene_file_runs_from_the_command_line[droplet.toml]",
    "tests/app/test_scene_files.py::test_every_scene_file_runs_from_the_command_line[implosion.toml]",
    "tests/sph/test_mirror.py::test_half_two_rarefaction_tube_equals_full",
    "tests/sph/test_axisymmetric.py::test_liquid_at_rest_and_in_uniform_motion_stays_so_next_to_the_axis",
    "tests/sph/test_axisymmetric.py::test_mass_and_axial_momentum_are_conserved_to_round_off",
    "tests/scenes/test_shock_tube.py::test_two_rarefactions_without_and_with_cavitation",
    "tests/sph/test_neighbors.py::test_layouts_give_identical_lists",
)
FAST_CASE = "[adaptive-muscl-cpu]"  # the one pair-flux case the daily tier keeps


def pytest_collection_modifyitems(config, items):
    for item in items:
        nid = item.nodeid
        hit = next((p for p in SLOW if nid.startswith(p)), None)
        if hit is None or (hit.endswith("bitwise[") and nid.endswith(FAST_CASE)):
            continue
        item.add_marker(pytest.mark.slow)
