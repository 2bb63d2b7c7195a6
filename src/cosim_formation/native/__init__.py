"""The C side of the package: one toolchain, the block-core ABI, C pieces cores share.

- :mod:`~cosim_formation.native.toolchain`: the compiler, its flags, the cache of
  libraries built at run time, and the one error of a failed build;
- :mod:`~cosim_formation.native.core`: what a block's C core is made of
  (:class:`~cosim_formation.native.core.CoreSpec`) and its generated configuration, for its
  FMU and for the compiled step loop alike; ``block_core.h``, the ABI every core
  implements;
- ``pcg64.c``: numpy's default generator in C, for the cores that draw random numbers.
"""

from cosim_formation.native.core import CoreSpec, Variable
from cosim_formation.native.toolchain import FLAGS, compile_shared, compiler, library

__all__ = ["FLAGS", "CoreSpec", "Variable", "compile_shared", "compiler", "library"]
