"""The whole scenario as one FMI 2.0 / 3.0 Co-Simulation FMU (``cosim-formation export-fmu``).

- :mod:`~cosim_formation.single.carry`: what the single FMU refuses, by key;
- :mod:`~cosim_formation.single.forms`: the built diagram's C forms, block by block;
- :mod:`~cosim_formation.single.codegen`: the generated C (units, static set-up tables);
- :mod:`~cosim_formation.single.build`: the FMU, built on the block FMUs' builder;
- :mod:`~cosim_formation.single.cli`: the command.
"""
