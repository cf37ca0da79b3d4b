"""Validation suites of ``laserdrop validate``, by name: each returns a list of checks and writes its
own tables and plots into a subfolder."""

from __future__ import annotations

from . import acoustic, axisymmetric, radial, rayleigh, stability, tension, tube

#: suite name -> suite(out_dir, quick, **options) -> list[Check]
SUITES = {"shock_tube": tube.suite, "tension": tension.suite, "stability": stability.suite,
          "implosion": radial.suite, "axisymmetric": axisymmetric.suite, "acoustic": acoustic.suite,
          "rayleigh-plesset": rayleigh.suite}
