"""A throwaway PostgreSQL cluster for the tests: ``initdb`` + ``pg_ctl`` on a temporary
directory, listening on a Unix socket inside it only (no TCP port to collide with), password
authentication (SCRAM) so that a URL's password is really used.

Debian's ``postgresql`` package puts the server programs in ``/usr/lib/postgresql/N/bin``
(``.ci/run`` installs it). The server refuses to run as root: as root, the cluster is made and
run as the unprivileged ``postgres`` user (or ``nobody``) through ``runuser``.
"""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import subprocess
import tempfile
from pathlib import Path

#: Role, password and database of the throwaway cluster (a password with characters a URL
#: must escape would need quoting; this one needs none and is unlikely in other output).
USER = "acrobot"
PASSWORD = "s3cret-Pg-pw"
DATABASE = "postgres"


def server_bin() -> Path | None:
    """The directory of ``initdb`` and ``pg_ctl`` (the newest Debian one, else ``PATH``)."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=_version)
    if found:
        return Path(found[-1]).parent
    exe = shutil.which("initdb")
    return Path(exe).parent if exe else None


def _version(path: str) -> float:
    try:
        return float(Path(path).parts[-3])
    except ValueError:
        return 0.0


class Cluster:
    """A running cluster; :attr:`url` is its SQLAlchemy URL, :meth:`stop` ends it."""

    def __init__(self) -> None:
        bindir = server_bin()
        if bindir is None:
            raise RuntimeError("PostgreSQL's server is not installed (apt-get install postgresql)")
        self.bin = bindir
        self.root = Path(tempfile.mkdtemp(prefix="acrobot-pg-"))
        self.data = self.root / "data"
        self.log = self.root / "server.log"
        self._as: list[str] = []
        if os.geteuid() == 0:
            user = next(u for u in ("postgres", "nobody") if _has_user(u))
            pw = pwd.getpwnam(user)
            os.chown(self.root, pw.pw_uid, pw.pw_gid)
            self._as = ["runuser", "-u", user, "--"]
        pwfile = self.root / "pw"
        pwfile.write_text(PASSWORD + "\n")
        if self._as:
            os.chown(pwfile, pwd.getpwnam(self._as[2]).pw_uid, -1)
        self._run("initdb", "-D", str(self.data), "-U", USER, "--pwfile", str(pwfile),
                  "-A", "scram-sha-256", "-E", "UTF8", "--no-sync")  # fmt: skip
        pwfile.unlink()
        opts = f"-k {self.root} -c listen_addresses='' -c fsync=off"
        # -w: pg_ctl returns once the server accepts connections (its own readiness signal)
        self._run("pg_ctl", "-D", str(self.data), "-l", str(self.log), "-o", opts, "-w", "start")
        self.url = f"postgresql://{USER}:{PASSWORD}@/{DATABASE}?host={self.root}"

    def _run(self, prog: str, *args: str) -> None:
        cmd = [*self._as, str(self.bin / prog), *args]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=self.root)
        if out.returncode != 0:
            log = self.log.read_text() if self.log.exists() else ""
            raise RuntimeError(f"{prog} failed: {out.stderr.strip()} {log[-2000:]}")

    def stop(self) -> None:
        """Stop the server at once and remove its directory."""
        try:
            self._run("pg_ctl", "-D", str(self.data), "-m", "immediate", "-w", "stop")
        finally:
            shutil.rmtree(self.root, ignore_errors=True)


def _has_user(name: str) -> bool:
    try:
        pwd.getpwnam(name)
    except KeyError:
        return False
    return True
