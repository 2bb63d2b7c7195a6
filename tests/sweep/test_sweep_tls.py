"""Campaigns on a TLS-secured Dask scheduler (certificates made here, loopback only)."""

import shutil
import subprocess

import pytest
from campaign_files import small_campaign

from cosim_formation import cli
from cosim_formation.errors import CosimError
from cosim_formation.sweep import load_campaign, run_campaign
from cosim_formation.sweep.cli import tls_security

needs_openssl = pytest.mark.skipif(shutil.which("openssl") is None, reason="needs openssl")


@pytest.fixture(scope="module")
def certificates(tmp_path_factory):
    """A self-signed certificate for 127.0.0.1 (its own authority) and its key."""
    folder = tmp_path_factory.mktemp("tls")
    cert, key = folder / "cert.pem", folder / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-keyout", str(key), "-out", str(cert), "-subj", "/CN=127.0.0.1",
                    "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost"],
                   check=True, capture_output=True)
    return cert, key


@pytest.fixture(scope="module")
def tls_cluster(certificates):
    from distributed import LocalCluster
    from distributed.security import Security

    cert, key = (str(p) for p in certificates)
    security = Security(tls_ca_file=cert, tls_scheduler_cert=cert, tls_scheduler_key=key,
                        tls_worker_cert=cert, tls_worker_key=key, tls_client_cert=cert,
                        tls_client_key=key, require_encryption=True)
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                           protocol="tls", host="127.0.0.1", security=security,
                           dashboard_address=None)
    yield cluster
    cluster.close()


@needs_openssl
def test_a_campaign_runs_on_a_tls_scheduler(tls_cluster, certificates, write_campaign,
                                            tmp_path):
    address = tls_cluster.scheduler_address
    assert address.startswith("tls://127.0.0.1:")
    cert, key = certificates
    security = tls_security(ca=cert, cert=cert, key=key)
    loaded = load_campaign(write_campaign(small_campaign(runs=2)))
    result = run_campaign(loaded, out_dir=tmp_path / "out", scheduler=address,
                          security=security, report=False)
    assert result.complete and all(r["status"] == "ok" for r in result.records)


@needs_openssl
def test_a_client_without_certificates_is_refused(tls_cluster, write_campaign, tmp_path,
                                                   capsys):
    path = write_campaign(small_campaign(runs=1))
    code = cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler",
                     tls_cluster.scheduler_address, "--no-progress"])
    assert code == 2 and "needs --tls-ca, --tls-cert and --tls-key" in capsys.readouterr().err
    with pytest.raises(CosimError, match="TLS needs"):
        tls_security(ca=tmp_path / "ca.pem", cert=None, key=None)


@needs_openssl
def test_certificates_need_a_tls_address(certificates, write_campaign, tmp_path, capsys):
    cert, key = certificates
    path = write_campaign(small_campaign(runs=1))
    code = cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler",
                     "tcp://127.0.0.1:1", "--tls-ca", str(cert), "--tls-cert", str(cert),
                     "--tls-key", str(key), "--no-progress"])
    assert code == 2 and "must start with tls://" in capsys.readouterr().err


def test_local_workers_are_started_ignoring_ctrl_c():
    import signal
    import sys

    from cosim_formation.sweep.execute import _children_ignore_sigint

    code = "import signal; print(signal.getsignal(signal.SIGINT) == signal.SIG_IGN)"
    # Ctrl-C handled here as in a terminal, whatever this process was started with (a
    # shell without job control starts its background commands ignoring it)
    started = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with _children_ignore_sigint():
            inside = subprocess.run([sys.executable, "-c", code], capture_output=True,
                                    text=True)
        after = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    finally:
        signal.signal(signal.SIGINT, started)
    assert inside.stdout.strip() == "True" and after.stdout.strip() == "False"
