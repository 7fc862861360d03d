"""ffplan.campaign on a real 2-worker distributed.LocalCluster (worker processes): the table is bit-identical to
the serial one, an existing client is used unchanged, and a worker killed mid-campaign loses nothing."""
import os
import signal
import socket

import pytest

pd = pytest.importorskip("pandas")
distributed = pytest.importorskip("distributed")

from ffplan import campaign  # noqa: E402

DISP = {"I0": ("normal", 0.02), "m2": ("uniform", 0.05), "l1": ("normal", 0.01)}
N, N_OUT = 120, 5


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                       silence_logs=50)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def serial_table(params, paper_plan):
    return campaign.monte_carlo(params, paper_plan, N, DISP, seed=11, client="serial", n_out=N_OUT,
                                progress=False).table


def test_two_workers_give_the_serial_table_exactly(params, paper_plan, client, serial_table):
    r = campaign.monte_carlo(params, paper_plan, N, DISP, seed=11, client=client, chunk_size=7, n_out=N_OUT,
                             progress=False)
    assert r.stats["mode"] == "dask" and r.stats["workers"] == 2 and r.stats["chunks_run"] == 18
    pd.testing.assert_frame_equal(r.table, serial_table, check_exact=True)
    assert client.status == "running" and len(client.nthreads()) == 2  # the caller's cluster, unchanged


def test_by_address_with_another_chunking(params, paper_plan, client, serial_table):
    r = campaign.monte_carlo(params, paper_plan, N, DISP, seed=11, client=client.scheduler.address, chunk_size=40,
                             n_out=N_OUT, progress=False)
    pd.testing.assert_frame_equal(r.table, serial_table, check_exact=True)
    assert client.status == "running"


class _KillOnce(distributed.WorkerPlugin):
    """Kills its worker's process (SIGKILL, no clean-up) when a third task starts executing there; once per
    test (an exclusive-create flag file), so the worker the nanny restarts is left alone."""

    def __init__(self, flag):
        self.flag = str(flag)
        self.started = 0

    def transition(self, key, start, finish, **kwargs):
        if finish != "executing":
            return
        self.started += 1
        if self.started == 3:
            try:
                fd = os.open(self.flag, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                return
            os.write(fd, str(os.getpid()).encode())
            os.close(fd)
            os.kill(os.getpid(), signal.SIGKILL)


def test_a_killed_worker_loses_nothing(params, paper_plan, client, serial_table, tmp_path):
    flag = tmp_path / "killed"
    pids_before = set(client.run(os.getpid).values())
    client.register_plugin(_KillOnce(flag), name="kill-once")
    try:
        r = campaign.monte_carlo(params, paper_plan, N, DISP, seed=11, client=client, chunk_size=4, n_out=N_OUT,
                                 progress=False, out=tmp_path / "mc")
    finally:
        client.unregister_worker_plugin("kill-once")
    assert flag.exists() and int(flag.read_text()) in pids_before  # a worker process really died mid-campaign
    pd.testing.assert_frame_equal(r.table, serial_table, check_exact=True)
    assert len(list((tmp_path / "mc" / "chunks").glob("runs-*.npz"))) == r.stats["chunks_run"] == 30


def test_unreachable_scheduler_is_a_value_error(params, paper_plan):
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ValueError, match=rf"scheduler 'tcp://127.0.0.1:{port}': cannot connect within 0.5 s"):
        campaign.monte_carlo(params, paper_plan, 10, DISP, client=f"tcp://127.0.0.1:{port}", connect_timeout=0.5)


def test_a_local_cluster_of_its_own(params, paper_plan, serial_table):
    # client='local': the campaign starts a LocalCluster (here 1 worker process) and closes it at the end
    r = campaign.monte_carlo(params, paper_plan, N, DISP, seed=11, client="local", n_workers=1, n_out=N_OUT,
                             progress=False)
    assert r.stats["mode"] == "dask" and r.stats["workers"] == 1
    pd.testing.assert_frame_equal(r.table, serial_table, check_exact=True)


def test_atlas_on_the_cluster_is_the_serial_atlas(params, client):
    import numpy as np

    from conftest import THETA_FIN, THETA_IN

    args = (params, THETA_IN, THETA_FIN[1], THETA_FIN[2], ("I0", np.linspace(1.0, 3.0, 5)), ("r1/l1", [0.5, 1.0, 2.0]))
    a = campaign.atlas(*args, client=client, chunk_size=2, progress=False)
    b = campaign.atlas(*args, client="serial", progress=False)
    assert a.stats["mode"] == "dask" and a.stats["chunks_run"] == 8
    pd.testing.assert_frame_equal(a.table, b.table, check_exact=True)
