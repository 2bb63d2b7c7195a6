"""Exchange with other FMI tools: SSP packages of the formation and cross-check results.

- :mod:`~cosim_formation.ssp.expressible`: what of a scenario an SSP package refuses;
- :mod:`~cosim_formation.ssp.system`: the scenario's diagram as FMUs and connections;
- :mod:`~cosim_formation.ssp.timing`: base step, step size hints, feedthrough depth;
- :mod:`~cosim_formation.ssp.fmus`: each component's FMU, with its values as defaults
  (the block FMUs built once and cached);
- :mod:`~cosim_formation.ssp.ssd`, :mod:`~cosim_formation.ssp.package`: the SSP 1.0 files;
- :mod:`~cosim_formation.ssp.loader`: our master flies an SSP package;
- :mod:`~cosim_formation.ssp.compare`: a package's flight against the scenario's;
- :mod:`~cosim_formation.ssp.channel_example`: two plain FMUs through the channel FMU;
- :mod:`~cosim_formation.ssp.crosscheck`: results in the FMI cross-check form.
"""
