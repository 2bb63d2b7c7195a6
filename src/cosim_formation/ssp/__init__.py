"""Exchange with other FMI tools: SSP packages of the formation and cross-check results.

- :mod:`~cosim_formation.ssp.expressible`: what of a scenario an SSP package can carry;
- :mod:`~cosim_formation.ssp.system`: the formation of Fig. 3 as FMUs and connections;
- :mod:`~cosim_formation.ssp.ssd`, :mod:`~cosim_formation.ssp.package`: the SSP 1.0 files;
- :mod:`~cosim_formation.ssp.loader`: our master flies an SSP package;
- :mod:`~cosim_formation.ssp.crosscheck`: results in the FMI cross-check form.
"""
