"""A study on a Ray cluster given by ``--address``: a real second Ray instance (``ray start
--head`` in a subprocess, 1 CPU, its own temp folder so no other Ray on this machine finds it),
the model's folder shipped as the job's ``working_dir``, the rows the same as the local run's.

This module starts its own Ray (not ``conftest.local_ray``): the driver must join the cluster
the address names, not a Ray already initialised in this process."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from conftest import SAMPLE_GLIDER
from test_study import LAUNCHES, table

from wingstudio.cli import main
from wingstudio.study import load_study, read_results, run_study

pytestmark = pytest.mark.ray

RAY = Path(sys.executable).with_name("ray")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture()
def cluster():
    """``ray start --head --block`` on a free port; stopped by ending that process (it stops the
    processes it started) rather than ``ray stop``, which would stop every Ray on the machine."""
    import ray

    assert not ray.is_initialized()
    port = _free_port()
    temp = tempfile.mkdtemp(prefix="wsray", dir="/tmp")  # short: Ray's socket paths are limited
    env = {**os.environ, "RAY_TMPDIR": temp, "PYTHONPATH": str(Path(__file__).parents[1])}
    head = subprocess.Popen([str(RAY), "start", "--head", f"--port={port}", "--num-cpus=1",
                             "--include-dashboard=false", f"--temp-dir={temp}", "--block"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    address = f"127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:  # up when its GCS answers
            assert head.poll() is None, head.stdout.read() if head.stdout else "ray start failed"
            status = subprocess.run([str(RAY), "status", f"--address={address}"], env=env,
                                    capture_output=True, text=True)
            if status.returncode == 0:
                break
            assert time.monotonic() < deadline, status.stdout + status.stderr
            time.sleep(1.0)
        yield address
    finally:
        ray.shutdown()
        head.terminate()
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, 9)
            head.wait()
        shutil.rmtree(temp, ignore_errors=True)


def test_a_study_on_a_cluster_ships_the_model_and_gives_the_local_rows(tmp_path, cluster, capsys
                                                                       ) -> None:
    import ray

    model_dir = tmp_path / "glider"
    shutil.copytree(SAMPLE_GLIDER.parent, model_dir)
    study_path = model_dir / "launches.toml"
    study_path.write_text('model = "glider.urdf"\n'
                          + LAUNCHES.replace("samples = 6", "samples = 3"))
    study = load_study(study_path)
    local = table(run_study(study, local=True).rows)
    study.results_path.unlink()

    assert main(["study", "run", str(study_path), "--address", cluster]) == 0
    out = capsys.readouterr().out
    assert "3 run now (0 already in the results) on 1 worker(s)" in out and "3 ok, 0 failed" in out
    assert ray.is_initialized() and ray.cluster_resources().get("CPU") == 1.0  # the cluster's
    rows = read_results(study.results_path)
    assert {r["worker"] for r in rows}.isdisjoint({os.getpid()})
    assert table(rows) == local

    @ray.remote
    def shipped() -> tuple[str, list[str]]:
        return os.getcwd(), sorted(os.listdir("."))

    cwd, files = ray.get(shipped.remote())
    assert Path(cwd).resolve() != model_dir.resolve()          # Ray's unpacked copy of the folder
    assert {"glider.urdf", "launches.toml", "meshes"} <= set(files)
