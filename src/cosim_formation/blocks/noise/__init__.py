"""Measurement noise on a vehicle's measured positions: its block, its C core, its FMU.

- ``block.py``: :class:`MeasurementNoise`, the reference, with its generator
  (:func:`generator`, :func:`normal`) and the core's configuration (:func:`noise_spec`);
- ``noise_core.c``: the same once in C (``native/block_core.h``, on numpy's PCG64 in
  ``native/pcg64.c``), compiled into the compiled step loop and into the noise FMU.
"""

from cosim_formation.blocks.noise.block import (
    MeasurementNoise,
    generator,
    noise_spec,
    normal,
)

__all__ = ["MeasurementNoise", "generator", "noise_spec", "normal"]
