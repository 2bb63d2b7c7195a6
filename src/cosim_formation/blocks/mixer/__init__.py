"""The PWM motor mixer of paper eq. (22): its block, its C core, its FMU description.

- ``block.py``: :class:`MotorMixer` and :func:`mix`, eq. (22) written once in Python (the
  reference), with the core's configuration (:func:`mixer_spec`) and its values;
- ``mixer_core.c``: eq. (22) once in C (``native/block_core.h``), compiled into the
  compiled step loop and into the mixer's FMU alike.
"""

from cosim_formation.blocks.mixer.block import MotorMixer, mix, mixer_parameters, mixer_spec

__all__ = ["MotorMixer", "mix", "mixer_parameters", "mixer_spec"]
