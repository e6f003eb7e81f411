"""A real single-node SLURM cluster for the tests (Debian's slurm-wlm and munge, as root).

The recipe of DESIGN.md: munged with a fresh key, then slurmctld and slurmd from a
generated slurm.conf (proctrack/linuxproc, task/none, SlurmUser=root, one node with
all CPUs), state and spool in a temporary folder. Client commands find the cluster
through the SLURM_CONF environment variable, which :func:`start` sets.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import time
from pathlib import Path

CONF = """\
ClusterName=granwaves-test
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={d_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket={munge_socket}
CryptoType=crypto/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation={state}
SlurmdSpoolDir={spool}
SlurmctldPidFile={run}/slurmctld.pid
SlurmdPidFile={run}/slurmd.pid
SlurmctldLogFile={run}/slurmctld.log
SlurmdLogFile={run}/slurmd.log
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
MaxArraySize=10001
MinJobAge=300
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class SlurmCluster:
    def __init__(self, root: Path) -> None:
        self.root = root
        self.procs: list[subprocess.Popen] = []
        self.env_before: str | None = None

    def start(self, timeout: float = 60.0) -> None:
        for tool in ("munged", "mungekey", "slurmctld", "slurmd", "sbatch"):
            if shutil.which(tool) is None and not Path(f"/usr/sbin/{tool}").exists():
                raise RuntimeError(
                    f"{tool} missing: run scripts/setup.sh (apt-get install slurm-wlm munge)"
                )
        r = self.root
        for sub in ("munge", "state", "spool", "run"):
            (r / sub).mkdir(parents=True, exist_ok=True)
        key = r / "munge" / "munge.key"
        subprocess.run(["mungekey", "--create", "--keyfile", str(key), "--force"], check=True)
        key.chmod(0o400)
        sock = r / "munge" / "munge.socket"
        subprocess.run(
            [
                "munged",
                "--force",
                "--key-file",
                str(key),
                "--socket",
                str(sock),
                "--pid-file",
                str(r / "munge" / "munged.pid"),
                "--log-file",
                str(r / "munge" / "munged.log"),
                "--seed-file",
                str(r / "munge" / "seed"),
            ],
            check=True,
        )
        host = socket.gethostname().split(".")[0]
        conf = r / "slurm.conf"
        conf.write_text(
            CONF.format(
                host=host,
                ctld_port=_free_port(),
                d_port=_free_port(),
                munge_socket=sock,
                state=r / "state",
                spool=r / "spool",
                run=r / "run",
                cpus=os.cpu_count() or 1,
            )
        )
        self.env_before = os.environ.get("SLURM_CONF")
        os.environ["SLURM_CONF"] = str(conf)
        self.procs.append(
            subprocess.Popen(
                ["slurmctld", "-D", "-i", "-f", str(conf)],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        self.procs.append(
            subprocess.Popen(
                ["slurmd", "-D", "-f", str(conf), "-N", host],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            out = subprocess.run(["sinfo", "-h", "-o", "%t"], capture_output=True, text=True)
            if out.returncode == 0 and out.stdout.strip() in ("idle", "mix", "alloc"):
                return
            time.sleep(0.5)
        logs = "\n".join(
            (r / "run" / f).read_text()[-2000:]
            for f in ("slurmctld.log", "slurmd.log")
            if (r / "run" / f).exists()
        )
        self.stop()
        raise RuntimeError(f"SLURM did not come up in {timeout:g} s:\n{logs}")

    def stop(self) -> None:
        for p in self.procs:
            p.terminate()
        for p in self.procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        pid = self.root / "munge" / "munged.pid"
        if pid.exists():
            try:
                os.kill(int(pid.read_text().strip()), 15)
            except (ProcessLookupError, ValueError):
                pass
        if self.env_before is None:
            os.environ.pop("SLURM_CONF", None)
        else:
            os.environ["SLURM_CONF"] = self.env_before
