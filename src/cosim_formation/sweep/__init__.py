"""Monte-Carlo campaigns: many scenario runs with varied parameters, on Dask.

:func:`load_campaign` reads and checks a campaign file (``scenarios/campaigns/*.toml``);
:func:`run_campaign` flies its missing runs on a local Dask cluster, a running scheduler,
or in this process, records each run in the output folder and writes the table
``runs.csv`` and the report. Key paths (:mod:`~cosim_formation.scenario.keypath`) address
the scenario values a campaign varies.
"""

from cosim_formation.sweep.campaign import LoadedCampaign, load_campaign
from cosim_formation.sweep.execute import CampaignResult, run_campaign
from cosim_formation.sweep.sampling import RunSpec, spec, specs
from cosim_formation.sweep.schema import Campaign
from cosim_formation.sweep.worker import execute_run

__all__ = [
    "Campaign",
    "CampaignResult",
    "LoadedCampaign",
    "RunSpec",
    "execute_run",
    "load_campaign",
    "run_campaign",
    "spec",
    "specs",
]
