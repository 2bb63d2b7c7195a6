"""``cosim-formation sweep CAMPAIGN``: run a Monte-Carlo campaign of scenario runs on Dask."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from cosim_formation.atomic import check_output, output_lock
from cosim_formation.atomic import identity as output_identity
from cosim_formation.errors import CosimError, ScenarioError, SimulationError
from cosim_formation.options import add_fmu_dir, show_progress
from cosim_formation.resources import resolve_scenario
from cosim_formation.sweep.campaign import LoadedCampaign, load_campaign
from cosim_formation.sweep.execute import check_security, run_campaign


def _count(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, found {text}")
    return value


def tls_security(*, ca: Path | None, cert: Path | None, key: Path | None) -> Any:
    """A Dask Security requiring TLS from the three PEM files, or None when none is given."""
    given = {"--tls-ca": ca, "--tls-cert": cert, "--tls-key": key}
    if all(v is None for v in given.values()):
        return None
    missing = [k for k, v in given.items() if v is None]
    if missing:
        raise CosimError(f"TLS needs --tls-ca, --tls-cert and --tls-key; missing {missing}")
    for option, path in given.items():
        if path is None or not Path(path).is_file():
            raise CosimError(f"{option} {path}: no such file")
    from distributed.security import Security

    return Security(tls_ca_file=str(ca), tls_client_cert=str(cert), tls_client_key=str(key),
                    require_encryption=True)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``sweep``."""
    parser.add_argument("campaign", help="campaign file (TOML), or the name of a shipped "
                        "one, e.g. campaigns/delay-loss-limit")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: results/sweeps/<campaign name>); "
                             "run the same command again to finish an interrupted campaign")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_count, default=None,
                       help="worker processes of the local Dask cluster (default: all "
                            "cores; 0: one run after another in this process)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="address of a running Dask scheduler, e.g. tcp://host:8786 "
                            "(its workers must see the FMUs at the same paths; default: a local "
                            "cluster)")
    tls = parser.add_argument_group(
        "TLS", "for --scheduler tls://HOST:PORT: an unsecured (tcp://) Dask scheduler runs "
               "any code that anyone who can reach it sends")
    for option, text in (("--tls-ca", "certificate of the authority that signed the "
                          "cluster's certificates (default: none, plain tcp://)"),
                         ("--tls-cert", "this client's certificate (default: none)"),
                         ("--tls-key", "this client's private key (default: none)")):
        tls.add_argument(option, type=Path, default=None, metavar="PEM", help=text)
    parser.add_argument("--max-runs", type=_count, default=None,
                        help="fly at most this many of the missing runs, spread over the "
                             "grid, then stop (default: all of them)")
    parser.add_argument("--fly", type=_count, default=None, metavar="N",
                        help="fly run N again, as 'run' flies a scenario, into "
                             "DIR/run-NNNNNN/ (its time series, figures and report); "
                             "default: fly the campaign")
    parser.add_argument("--force", action="store_true",
                        help="start again in a folder holding another campaign's runs or "
                             "other files (default: refused)")
    parser.add_argument("--retry-failed", action="store_true",
                        help="also fly again the recorded runs that failed (status failed "
                             "or error: a diverged run, an FMU that crashed or hung, a lost "
                             "worker); by default a recorded run is never flown again")
    add_fmu_dir(parser)
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (one is shown only when stderr is a terminal)")


def run(args: argparse.Namespace) -> int:
    """Load the campaign, fly its missing runs, write the table and the report."""
    given, args.campaign = args.campaign, resolve_scenario(args.campaign)
    out = args.out if args.out is not None else Path("results") / "sweeps" / \
        args.campaign.stem
    check_output(out, folder=True, replace=False)  # a campaign's folder is written into
    security = tls_security(ca=args.tls_ca, cert=args.tls_cert, key=args.tls_key)
    check_security(args.scheduler, security)
    loaded = load_campaign(given, fmu_dirs=args.fmu_dir)
    if args.fly is not None:
        return _fly(args, loaded, out)
    result = run_campaign(loaded, out_dir=out, workers=args.workers,
                          scheduler=args.scheduler,
                          progress=show_progress(no_progress=args.no_progress),
                          max_runs=args.max_runs, security=security,
                          retry_failed=args.retry_failed, force=args.force)
    lines = [f"{args.campaign}: {result.executed} runs flown, {result.skipped} already "
             f"recorded, {len(result.records)} of {result.total} in {result.table}"]
    if result.failed:
        lines.append(f"  {result.failed} runs failed (status and error in the table)")
    report = out / "report.html"
    if report.is_file():
        lines.append(f"  report: {report}")
    sys.stdout.write("\n".join(lines) + "\n")
    if not result.complete and args.max_runs is None:
        raise CosimError(f"{args.campaign}: {result.total - len(result.records)} runs are "
                         "missing; run the same command again to fly them")
    return 0


def _fly(args: argparse.Namespace, loaded: LoadedCampaign, out: Path) -> int:
    """``--fly N``: run N again, written like ``run`` writes a scenario, into ``DIR/run-NNNNNN/``.

    The run's scenario is the base, ``[set]``, its drawn parameter values and seed
    (:func:`cosim_formation.sweep.sampling.spec`, the same on every machine); the folder
    gets the time series, summary.json, the figures, report.html and scenario.toml (which
    ``run`` flies again).
    """
    from cosim_formation.scenario.cli import command_line
    from cosim_formation.scenario.loader import scenario_from_data
    from cosim_formation.scenario.run import run_scenario
    from cosim_formation.scenario.swap import check_plants
    from cosim_formation.sweep import sampling

    index, total = args.fly, loaded.campaign.total_runs
    if not 0 <= index < total:
        raise ScenarioError(f"--fly {index}: {loaded.path} has runs 0 to {total - 1}")
    run = sampling.spec(loaded, index)
    folder = out / f"run-{index:06d}"
    identity = output_identity("sweep", loaded.path, {"--fly": index})
    check_output(folder, folder=True, identity=identity, force=args.force)
    scenario = scenario_from_data(run.scenario, path=loaded.base_path,
                                  source=f"{loaded.path} run {index}",
                                  fmu_dirs=loaded.fmu_dirs)
    check_plants(scenario)
    overrides: dict[str, Any] = {"--fly": index, **{f"parameter {k}": v
                                                    for k, v in run.values.items()}}
    if run.scenario_seed is not None:
        overrides["simulation.seed"] = run.scenario_seed
    with output_lock(folder):
        outcome = run_scenario(scenario, out_dir=folder,
                               progress=show_progress(no_progress=args.no_progress),
                               command=command_line(args), overrides=overrides,
                               identity=identity)
    summary = outcome.summary
    shown = ", ".join(f"{k} = {v}" for k, v in run.values.items())
    lines = [f"{args.campaign}: run {index} ({shown or 'no parameters'}) flown again: "
             f"{summary['steps']} steps; results in {folder}"]
    for name, metrics in summary["followers"].items():
        if metrics["max_after_settle"] is not None:
            lines.append(f"  {name}: max formation error after {summary['settle_time']:g} s "
                         f"{metrics['max_after_settle']:.4g} m")
    lines.append(f"  report: {folder / 'report.html'}")
    sys.stdout.write("\n".join(lines) + "\n")
    if not outcome.complete:
        raise SimulationError(f"{args.campaign}: run {index} stopped at t = "
                              f"{summary['time_reached']} s: {outcome.error}")
    return 0
