"""How far a co-simulation is from the continuous closed loop it samples.

- :mod:`~cosim_formation.accuracy.source_times`: which leader sample a follower holds at
  each instant of continuous time (delays, down windows, relaying);
- :mod:`~cosim_formation.accuracy.reference`: the scenario's loop with continuous
  controllers, solved monolithically with scipy (method of steps for the delays);
- :mod:`~cosim_formation.accuracy.convergence`: flights at several macro steps and
  algorithms against that reference and against the finest step, the observed order;
- the error estimate of one run (the same flight at half the step) is
  :mod:`cosim_formation.scenario.estimate`, which ``run --estimate-error`` uses.
"""
