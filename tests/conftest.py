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
