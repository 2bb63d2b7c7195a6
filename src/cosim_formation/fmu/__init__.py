"""FMUs as blocks: the only package that imports fmpy.

:class:`FMUBlock` runs any FMI 2.0 or 3.0 Co-Simulation FMU in the master;
:class:`PlantBlock` adds the plant-interface check of the project's plants.
"""

from cosim_formation.fmu.block import FMUBlock
from cosim_formation.fmu.description import load_description
from cosim_formation.fmu.plant import PlantBlock, check_plant_interface

__all__ = ["FMUBlock", "PlantBlock", "check_plant_interface", "load_description"]
