"""A one-node Slurm cluster for the tests, started from a private slurm.conf.

Debian's slurm-wlm and munge (scripts/setup.sh) run without systemd: munged,
slurmctld and slurmd are started here in the foreground (-F / -D) as child
processes, so that their pids are known and they are stopped by those pids,
whatever happens to the test. Everything they write (key, sockets, state,
spool, logs) is in one fresh temporary folder; the two Slurm ports are chosen
free on 127.0.0.1 and the node's address is 127.0.0.1, so that two instances
do not meet and nothing leaves the machine.

The node is this machine (`hostname -s`) with its CPUs (`nproc`), run as the
current user (root: the daemons need it). proctrack/linuxproc and task/none
need no cgroups; there is no accounting database.

    with SlurmCluster() as cluster:
        subprocess.run(["sbatch", ...], env=cluster.env)
"""

import ctypes
import os
import re
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from pathlib import Path

DAEMONS = ("munged", "slurmctld", "slurmd")


def missing_tools():
    """The commands this module needs that are not installed."""
    tools = DAEMONS + ("sbatch", "squeue", "scontrol", "scancel", "sinfo")
    return [t for t in tools if shutil.which(t) is None
            and not os.path.exists(os.path.join("/usr/sbin", t))]


def _which(tool):
    return shutil.which(tool) or os.path.join("/usr/sbin", tool)


def _free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _die_with_parent():
    """In the child, before exec: a SIGTERM when the test process dies, so that
    not even a killed test (a CTest timeout) leaves a daemon behind. The
    daemons run in the foreground, so this reaches them, not a fork."""
    PR_SET_PDEATHSIG = 1
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


class ClusterError(RuntimeError):
    pass


class SlurmCluster:
    def __init__(self, workdir=None, conf=()):
        """workdir: an empty folder for the cluster's files, kept afterwards
        (default: a new temporary folder, removed by stop()); conf: more
        lines of slurm.conf."""
        self.extra_conf = list(conf)
        self.node = socket.gethostname().split(".")[0]
        self.cpus = len(os.sched_getaffinity(0))  # what nproc says
        # munge's socket path must fit in a sockaddr_un (108 bytes)
        if workdir is not None and len(str(workdir)) > 60:
            workdir = None
        self.remove_dir = workdir is None
        self.dir = Path(workdir) if workdir else Path(tempfile.mkdtemp(prefix="rockshed-slurm-"))
        self.procs = {}
        self.conf = self.dir / "slurm.conf"
        self.env = None

    # ---- start
    def __enter__(self):
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc):
        self.stop()
        return False

    def _spawn(self, name, argv, env):
        log = open(self.dir / ("%s.out" % name), "w")
        self.procs[name] = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, env=env,
                                            preexec_fn=_die_with_parent)
        log.close()

    def _check_alive(self):
        for name, proc in self.procs.items():
            if proc.poll() is not None:
                raise ClusterError("%s exited with status %s: %s" % (
                    name, proc.returncode, self.log_tail(name)))

    def log_tail(self, name, lines=15):
        text = ""
        for f in (self.dir / ("%s.out" % name), self.dir / ("%s.log" % name)):
            if f.exists():
                text += "\n".join(f.read_text(errors="replace").splitlines()[-lines:]) + "\n"
        return text

    def start(self):
        d = self.dir
        user = subprocess.run(["id", "-un"], stdout=subprocess.PIPE,
                              universal_newlines=True, check=True).stdout.strip()
        for sub in ("munge", "state", "spool"):
            (d / sub).mkdir(mode=0o700)
        key = d / "munge" / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        munge_socket = d / "munge" / "socket"
        ctld_port, slurmd_port = _free_port(), _free_port()
        while slurmd_port == ctld_port:
            slurmd_port = _free_port()
        self.conf.write_text("\n".join([
            "# written by tests/cluster/slurm_cluster.py",
            "ClusterName=rockshed-test",
            "SlurmctldHost=%s(127.0.0.1)" % self.node,
            "SlurmctldPort=%d" % ctld_port,
            "SlurmdPort=%d" % slurmd_port,
            "SlurmUser=%s" % user,
            "SlurmdUser=%s" % user,
            "AuthType=auth/munge",
            "CredType=cred/munge",
            "AuthInfo=socket=%s" % munge_socket,
            "StateSaveLocation=%s" % (d / "state"),
            "SlurmdSpoolDir=%s" % (d / "spool"),
            "SlurmctldPidFile=%s" % (d / "slurmctld.pid"),
            "SlurmdPidFile=%s" % (d / "slurmd.pid"),
            "SlurmctldLogFile=%s" % (d / "slurmctld.log"),
            "SlurmdLogFile=%s" % (d / "slurmd.log"),
            "ProctrackType=proctrack/linuxproc",
            "TaskPlugin=task/none",
            "SelectType=select/cons_tres",
            "SelectTypeParameters=CR_CPU",
            "SchedulerType=sched/backfill",
            "MpiDefault=none",
            "JobAcctGatherType=jobacct_gather/none",
            "AccountingStorageType=accounting_storage/none",
            "ReturnToService=2",
            "MinJobAge=600",
            "KillWait=5",
            "NodeName=%s NodeAddr=127.0.0.1 CPUs=%d State=UNKNOWN" % (self.node, self.cpus),
            "PartitionName=test Nodes=%s Default=YES MaxTime=INFINITE State=UP" % self.node,
        ] + self.extra_conf + [""]))
        env = dict(os.environ, SLURM_CONF=str(self.conf))
        for var in list(env):  # a test run inside an allocation must not leak it in
            if var.startswith("SLURM_") and var != "SLURM_CONF":
                del env[var]
        self.env = env

        self._spawn("munged", [_which("munged"), "--foreground", "--force",
                               "--socket=%s" % munge_socket, "--key-file=%s" % key,
                               "--pid-file=%s" % (d / "munge" / "munged.pid"),
                               "--seed-file=%s" % (d / "munge" / "munged.seed"),
                               "--log-file=%s" % (d / "munged.log")], env)
        self._wait(lambda: munge_socket.exists(), "munged's socket", 20)
        self._spawn("slurmctld", [_which("slurmctld"), "-D", "-f", str(self.conf)], env)
        self._wait(lambda: self._run(["scontrol", "ping"]).returncode == 0,
                   "slurmctld to answer", 30)
        self._spawn("slurmd", [_which("slurmd"), "-D", "-f", str(self.conf)], env)
        self._wait(self._node_ready, "the node to be idle", 60)

    def _run(self, argv, **kw):
        return subprocess.run(argv, env=self.env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, universal_newlines=True, **kw)

    def _node_ready(self):
        r = self._run(["sinfo", "-h", "-N", "-o", "%t"])
        return r.returncode == 0 and r.stdout.strip() in ("idle", "mix", "alloc")

    def _wait(self, ready, what, timeout):
        t0 = time.time()
        while time.time() - t0 < timeout:
            self._check_alive()
            if ready():
                return
            time.sleep(0.2)
        raise ClusterError("timed out after %d s waiting for %s; slurmctld: %s slurmd: %s" % (
            timeout, what, self.log_tail("slurmctld"), self.log_tail("slurmd")))

    # ---- use
    def run(self, argv, timeout=60):
        """A Slurm command against this cluster."""
        return self._run(argv, timeout=timeout)

    def wait_idle(self, timeout):
        """Wait until no job is pending or running; True if so in time."""
        t0 = time.time()
        while time.time() - t0 < timeout:
            self._check_alive()
            r = self._run(["squeue", "-h", "-o", "%i"])
            if r.returncode == 0 and not r.stdout.strip():
                return True
            time.sleep(0.5)
        return False

    def job_state(self, jobid):
        """JobState=... of every job (array tasks too) of JOBID, from scontrol."""
        r = self._run(["scontrol", "-o", "show", "job", str(jobid)])
        states = []
        for line in r.stdout.splitlines():
            fields = dict(f.split("=", 1) for f in line.split() if "=" in f)
            states.append(fields)
        return states

    # ---- stop
    def _job_processes(self, helpers=False):
        """pids of processes that carry this cluster's SLURM_CONF: the job step
        daemons slurmd started (they detach from it) and the jobs they run;
        with helpers, also the daemons' own children (slurmctld's
        slurmscriptd), which end with their parent."""
        mark = ("SLURM_CONF=%s" % self.conf).encode()
        daemons = {p.pid for p in self.procs.values()}
        found = []
        for entry in os.listdir("/proc"):
            if not entry.isdigit() or int(entry) in daemons | {os.getpid()}:
                continue
            try:
                with open("/proc/%s/environ" % entry, "rb") as f:
                    if mark not in f.read().split(b"\0"):
                        continue
                with open("/proc/%s/status" % entry) as f:
                    ppid = int(re.search(r"^PPid:\s*(\d+)", f.read(), re.M).group(1))
            except (OSError, AttributeError):
                continue
            if helpers or ppid not in daemons:
                found.append(int(entry))
        return found

    def stop(self):
        """Cancel the jobs, then stop slurmd, slurmctld and munged by the pids
        started here (TERM, then KILL after 10 s). Leaves nothing running."""
        if self.env is not None and "slurmctld" in self.procs and self.procs["slurmctld"].poll() is None:
            try:
                self._run(["scancel", "--full", "--user=%s" % os.getuid()], timeout=20)
                self._run(["scancel", "--full", "--user=%s" % os.getuid()], timeout=20)
            except (OSError, subprocess.SubprocessError):
                pass
            t0 = time.time()
            while time.time() - t0 < 15 and self._job_processes():
                time.sleep(0.3)
        for name in reversed(DAEMONS):
            proc = self.procs.get(name)
            if proc is None or proc.poll() is not None:
                continue
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        # job step daemons left behind by a killed slurmd
        for pid in self._job_processes(helpers=True):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        self.stopped = all(p.poll() is not None for p in self.procs.values())
        if self.remove_dir and self.stopped:
            shutil.rmtree(self.dir, ignore_errors=True)


if __name__ == "__main__":
    # a smoke test: python3 tests/cluster/slurm_cluster.py
    with SlurmCluster() as c:
        print(c.run(["sinfo"]).stdout)
        r = c.run(["sbatch", "--parsable", "--array=1-3", "-o", str(c.dir / "t-%a.out"),
                   "--wrap", "echo task $SLURM_ARRAY_TASK_ID on $(hostname -s)"])
        print(r.stdout)
        print("idle:", c.wait_idle(60))
        for f in sorted(c.dir.glob("t-*.out")):
            print(f.name, f.read_text().strip())
