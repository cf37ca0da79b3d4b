"""The one place that calls ``ti.init``.

Taichi falls back silently: ``ti.cuda`` on a machine without CUDA starts on x64, ``ti.gpu`` picks
Mesa lavapipe on a CPU machine.  :func:`init` asks for one arch explicitly, reads back the arch
Taichi really started on and refuses any difference.  It also checks that ``f64`` really computes in
double precision on the chosen device (a probe kernel), so a backend without f64 is refused up front.

The default precision is chosen per backend (:data:`DEFAULT_PRECISION`): f64 on the cpu (the validated
default; f32 saves ~15% there), f32 on the GPU backends, where f64 runs at a fraction of the f32 rate
(1/2 on an H100, 1/32-1/64 on consumer cards) and Vulkan shaders have no 64-bit pow.  In f32 the
conservation check reads a relative mass drift of ~1e-8..1e-7 (round-off of the sums), not ~1e-15.

:func:`read` is the one way the time-stepping code copies device data to the host: each call is a
blocking device-to-host transfer (a sync on a GPU), and :func:`host_reads` counts them, so the
reads per step are measured, not assumed.
"""


from dataclasses import dataclass

from .errors import BackendError

ARCHS = ("cpu", "vulkan", "cuda")
PRECISIONS = ("f32", "f64")
DEFAULT_PRECISION = {"cpu": "f64", "vulkan": "f32", "cuda": "f32"}  # when a run does not ask for one

# What Taichi reports for each arch we ask for (x64 and arm64 are both "cpu").
_ACCEPTED = {"cpu": {"x64", "arm64"}, "vulkan": {"vulkan"}, "cuda": {"cuda"}}


@dataclass(frozen=True)
class Backend:
    """The started backend: what was asked for and what Taichi reports."""

    arch: str  # "cpu" | "vulkan" | "cuda"
    precision: str  # "f32" | "f64"
    taichi_arch: str  # Taichi's own name, e.g. "x64"
    threads: int | None  # CPU threads (None: Taichi's default)

    def describe(self) -> str:
        t = f", {self.threads} threads" if self.threads else ""
        return f"{self.arch} ({self.taichi_arch}{t}), {self.precision}"


_current: Backend | None = None


def current() -> Backend:
    """The backend started by :func:`init` (raises if none was started)."""
    if _current is None:
        raise BackendError("no Taichi backend started: call laserdrop.backend.init() first")
    return _current


def init(arch: str = "cpu", precision: str | None = None, threads: int | None = None,
         debug: bool = False, quiet: bool = True) -> Backend:
    """Start Taichi on ``arch`` with default float ``precision`` (None: :data:`DEFAULT_PRECISION` of the
    arch); refuse silent fallbacks.

    Calling it again with the same arguments is a no-op; with different ones Taichi is reset.
    """
    global _current
    if arch not in ARCHS:
        raise BackendError(f"arch={arch!r} is not allowed; choose one of {', '.join(ARCHS)}")
    if precision is None:
        precision = DEFAULT_PRECISION[arch]
    if precision not in PRECISIONS:
        raise BackendError(f"precision={precision!r} is not allowed; choose one of {', '.join(PRECISIONS)}")
    if threads is not None and threads < 1:
        raise BackendError(f"threads={threads} is not allowed; it must be a positive integer")
    want = Backend(arch, precision, "", threads)
    if _current is not None and (_current.arch, _current.precision, _current.threads) == (
            want.arch, want.precision, want.threads):
        return _current

    import taichi as ti
    from taichi.lang import impl

    if _current is not None:
        _current = None  # a failed start below must not leave the old backend marked as running
        ti.reset()
    kwargs = dict(arch={"cpu": ti.cpu, "vulkan": ti.vulkan, "cuda": ti.cuda}[arch],
                  default_fp={"f32": ti.f32, "f64": ti.f64}[precision],
                  default_ip=ti.i32, debug=debug, offline_cache=True,
                  log_level=ti.WARN if quiet else ti.INFO, random_seed=0)
    if threads is not None:
        kwargs["cpu_max_num_threads"] = threads
    try:
        ti.init(**kwargs)
    except Exception as exc:  # Taichi raises assorted RuntimeErrors when a device is missing
        raise BackendError(f"arch={arch!r} could not be started: {exc}") from exc
    got = str(impl.current_cfg().arch).split(".")[-1]
    if got not in _ACCEPTED[arch]:
        ti.reset()
        raise BackendError(f"arch={arch!r} is not available on this machine (Taichi fell back to {got!r}); "
                           "install the driver or choose another --arch")
    if precision == "f64" and not _f64_works(ti):
        ti.reset()
        raise BackendError(f"precision='f64' is not supported by arch={arch!r} on this device (no 64-bit "
                           "arithmetic or pow in its kernels); use --precision f32")
    _current = Backend(arch, precision, got, threads)
    return _current


def _f64_works(ti) -> bool:
    """Probe: does a kernel on this device keep 1 + 1e-12 apart from 1, and compile a 64-bit pow (the
    Tait equation's; Vulkan's GLSL.std.450 Pow takes 32-bit operands only)?"""
    probe = ti.field(ti.f64, shape=())

    @ti.kernel
    def k(eps: ti.f64):
        probe[None] = (1.0 + eps) - 1.0

    @ti.kernel
    def power(x: ti.f64):
        probe[None] = ti.pow(x, 7.15)

    k(1e-12)
    if abs(probe[None] - 1e-12) >= 1e-15:
        return False
    try:
        power(1.01)
    except RuntimeError:  # the shader compiler refuses the instruction
        return False
    return abs(probe[None] - 1.01**7.15) < 1e-12


def sync() -> None:
    """Wait for all launched kernels (call before reading a timer)."""
    import taichi as ti

    ti.sync()


_reads = 0  # device-to-host reads made through read()


def read(field):
    """``field.to_numpy()``, counted: a blocking device-to-host copy (see :func:`host_reads`)."""
    global _reads
    _reads += 1
    return field.to_numpy()


def host_reads() -> int:
    """Number of :func:`read` calls so far in this process."""
    return _reads
