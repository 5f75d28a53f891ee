"""Local servers for sweeps beyond one machine (README, "Sweeps", "Several machines"): a
PostgreSQL server (studies and the MLflow server's backend), ``mlflow server`` on it and a Ray
head. ``make postgres`` runs :func:`main`; the tests start and stop the same servers.

    python -m adapt.local_servers postgres [--dir DIR] [--port PORT]

PostgreSQL refuses to run as root: as root the server runs as the OS user ``$ADAPT_PG_USER``
(default ``postgres``, created by Debian's package) through ``runuser``, and its folder is
handed to that user. Nothing here reads a password from a config: they are passed in by the
caller (the tests) or read by libpq from ``PGPASSWORD`` / ``~/.pgpass``.
"""

from __future__ import annotations

import argparse
import os
import pwd
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import quote

PG_USER_ENV = "ADAPT_PG_USER"
PG_BINDIR_ENV = "PG_BINDIR"


class ServerError(RuntimeError):
    """A server could not be found, started or reached (one line)."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(predicate: Callable[[], bool], timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.3)
    raise ServerError(f"timed out after {timeout:.0f} s waiting for {what}")


def pg_bindir() -> Path:
    """Folder of PostgreSQL's server programs: ``$PG_BINDIR``, else the folder of ``initdb`` on
    PATH, else the newest ``/usr/lib/postgresql/<version>/bin`` (Debian's packages)."""
    if os.environ.get(PG_BINDIR_ENV):
        return Path(os.environ[PG_BINDIR_ENV])
    found = shutil.which("initdb")
    if found:
        return Path(found).resolve().parent
    versions = sorted(
        Path("/usr/lib/postgresql").glob("*/bin/initdb"), key=lambda p: int(p.parts[-3])
    )
    if not versions:
        raise ServerError(
            "PostgreSQL server programs not found: apt-get install postgresql "
            f"(or set {PG_BINDIR_ENV} to the folder of initdb and pg_ctl)"
        )
    return versions[-1].parent


def server_user() -> str | None:
    """The OS user the server runs as when we are root (PostgreSQL refuses root), else None."""
    if os.geteuid() != 0:
        return None
    user = os.environ.get(PG_USER_ENV, "postgres")
    try:
        pwd.getpwnam(user)
    except KeyError:
        raise ServerError(
            f"running as root: PostgreSQL needs an unprivileged OS user to run as; "
            f"create one (useradd -r {user}) or set {PG_USER_ENV}"
        ) from None
    return user


def sql_literal(text: str) -> str:
    """``text`` as a PostgreSQL string constant: quotes doubled (standard-conforming strings,
    the default since PostgreSQL 9.1: a backslash is an ordinary character)."""
    if "\0" in text:
        raise ServerError("a NUL character cannot be in a PostgreSQL string")
    return "'" + text.replace("'", "''") + "'"


def sql_identifier(name: str) -> str:
    """``name`` as a quoted PostgreSQL identifier: double quotes doubled."""
    if "\0" in name:
        raise ServerError("a NUL character cannot be in a PostgreSQL name")
    return '"' + name.replace('"', '""') + '"'


@dataclass
class Postgres:
    """A PostgreSQL server in ``folder`` (data, socket, log) on 127.0.0.1:``port``.

    ``superuser_password`` set: every connection, local socket included, authenticates with
    scram-sha-256. Unset (``make postgres``): the local socket, in a folder only the owner may
    enter, trusts its OS user; TCP still asks for a password (scram-sha-256).
    """

    folder: Path
    port: int = field(default_factory=free_port)
    superuser_password: str | None = None
    host: str = "127.0.0.1"
    superuser: str = "postgres"

    def __post_init__(self) -> None:
        self.folder = Path(self.folder).resolve()
        self.bindir = pg_bindir()
        self.user = server_user()

    @property
    def data(self) -> Path:
        return self.folder / "data"

    @property
    def socket_dir(self) -> Path:
        return self.folder / "socket"

    @property
    def log(self) -> Path:
        return self.folder / "server.log"

    def _command(self, program: str, *args: str) -> list[str]:
        command = [str(self.bindir / program), *args]
        return ["runuser", "-u", self.user, "--", *command] if self.user else command

    def _run(self, program: str, *args: str, env: Mapping[str, str] | None = None) -> str:
        proc = subprocess.run(
            self._command(program, *args),
            capture_output=True,
            text=True,
            timeout=120,
            env={**os.environ, **(env or {})},
            cwd=self.folder,
        )
        if proc.returncode != 0:
            lines = (proc.stderr or proc.stdout).strip().splitlines() or ["(no output)"]
            raise ServerError(f"{program} failed: {lines[-1]}")
        return proc.stdout

    def _hand_over(self, *paths: Path) -> None:
        if self.user:
            entry = pwd.getpwnam(self.user)
            for path in paths:
                os.chown(path, entry.pw_uid, entry.pw_gid)

    def init(self) -> None:
        """``initdb`` (once): UTF-8, the superuser, pg_hba as described in the class."""
        if (self.data / "PG_VERSION").is_file():
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        self.socket_dir.mkdir(mode=0o700, exist_ok=True)
        self._hand_over(self.folder, self.socket_dir)
        if self.user and subprocess.run(["runuser", "-u", self.user, "--", "test", "-w",
                                         str(self.folder)]).returncode != 0:
            raise ServerError(
                f"the OS user {self.user} cannot reach {self.folder}: every folder above it "
                "must be enterable by others (chmod o+x), or choose another folder"
            )
        args = ["-D", str(self.data), "-U", self.superuser, "-E", "UTF8", "--locale=C.UTF-8"]
        if self.superuser_password:
            pwfile = self.folder / "superuser.pw"
            pwfile.write_text(self.superuser_password + "\n")
            pwfile.chmod(0o600)
            self._hand_over(pwfile)
            try:
                self._run("initdb", *args, "--auth=scram-sha-256", f"--pwfile={pwfile}")
            finally:
                pwfile.unlink()
        else:
            self._run("initdb", *args, "--auth-local=trust", "--auth-host=scram-sha-256")

    def options(self) -> str:
        return (
            f"-c listen_addresses={self.host} -c port={self.port} "
            f"-c unix_socket_directories={self.socket_dir} -c unix_socket_permissions=0700 "
            "-c password_encryption=scram-sha-256"
        )

    def start(self) -> None:
        self.init()
        self._run("pg_ctl", "-D", str(self.data), "-l", str(self.log), "-o", self.options(),
                  "-w", "-t", "60", "start")

    def stop(self) -> None:
        if (self.data / "postmaster.pid").exists():
            self._run("pg_ctl", "-D", str(self.data), "-m", "fast", "-w", "stop")

    def psql(self, sql: str, database: str = "postgres") -> str:
        """Run ``sql`` as the superuser over the local socket."""
        env = {"PGPASSWORD": self.superuser_password} if self.superuser_password else {}
        return self._run(
            "psql", "-X", "-q", "-v", "ON_ERROR_STOP=1", "-h", str(self.socket_dir),
            "-p", str(self.port), "-U", self.superuser, "-d", database, "-c", sql, env=env,
        )

    def create_role(self, role: str, password: str | None, databases: tuple[str, ...]) -> None:
        """A login role (scram-sha-256 password) owning ``databases`` (created if missing).
        Names and the password are data: quoted by PostgreSQL's rules (:func:`sql_literal`,
        :func:`sql_identifier`)."""
        exists = self.psql(f"SELECT 1 FROM pg_roles WHERE rolname = {sql_literal(role)}")
        if "1" not in exists.split():
            self.psql(f"CREATE ROLE {sql_identifier(role)} LOGIN")
        if password is not None:
            self.psql(f"ALTER ROLE {sql_identifier(role)} PASSWORD {sql_literal(password)}")
        for database in databases:
            found = self.psql(f"SELECT 1 FROM pg_database WHERE datname = {sql_literal(database)}")
            if "1" not in found.split():
                self.create_database(database, role)

    def create_database(self, name: str, owner: str) -> None:
        self.psql(f"CREATE DATABASE {sql_identifier(name)} OWNER {sql_identifier(owner)}")

    def dump(self, database: str) -> str:
        """``pg_dump`` of ``database`` (schema and data) as text."""
        env = {"PGPASSWORD": self.superuser_password} if self.superuser_password else {}
        return self._run(
            "pg_dump", "-h", str(self.socket_dir), "-p", str(self.port), "-U", self.superuser,
            database, env=env,
        )

    def url(self, role: str, database: str, *, socket: bool = False) -> str:
        """SQLAlchemy URL without a password (libpq reads ``PGPASSWORD`` or ``.pgpass``); the
        role percent-encoded (SQLAlchemy decodes it; it reads the database as it is)."""
        if "?" in database or "/" in database:
            raise ServerError(f"database {database!r}: a URL cannot name it ('?' or '/')")
        role = quote(role, safe="")
        if socket:
            return f"postgresql://{role}@/{database}?host={self.socket_dir}&port={self.port}"
        return f"postgresql://{role}@{self.host}:{self.port}/{database}"


@dataclass
class Process:
    """A server process in its own process group (so that it and its children stop together)."""

    proc: subprocess.Popen
    log: Path

    def tail(self, n: int = 2000) -> str:
        return self.log.read_text(errors="replace")[-n:] if self.log.exists() else ""

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout: float = 30, group: bool = True) -> None:
        """SIGTERM to the process group (``group``) or to the leader only (which then stops
        its children, as ``ray start --block`` does); SIGKILL to the group after ``timeout``."""
        if self.proc.poll() is None:
            if group:
                os.killpg(self.proc.pid, signal.SIGTERM)
            else:
                self.proc.terminate()
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                pass
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)  # whatever of the group is left
        except ProcessLookupError:
            pass
        self.proc.wait(timeout=timeout)


def start_process(
    command: list[str], log: Path, env: Mapping[str, str], cwd: Path | None = None
) -> Process:
    """``command`` in a session of its own (so :meth:`Process.stop` reaches its children),
    its output into ``log``."""
    handle = log.open("w")
    proc = subprocess.Popen(
        command,
        stdout=handle,
        stderr=subprocess.STDOUT,
        start_new_session=True,
        env=dict(env),
        cwd=cwd,
    )
    return Process(proc, log)


def http_ok(url: str) -> bool:
    try:
        with urllib.request.urlopen(url, timeout=2) as response:
            return response.status == 200
    except OSError:
        return False


def mlflow_server(
    folder: Path,
    backend: str,
    env: Mapping[str, str],
    *,
    basic_auth: bool = False,
    host: str = "127.0.0.1",
    port: int | None = None,
    workers: int = 2,
) -> tuple[str, Process]:
    """``mlflow server`` on ``backend`` (e.g. PostgreSQL, its password in ``env``'s
    PGPASSWORD), artifacts proxied into ``folder/artifacts``; with ``basic_auth`` MLflow's own
    authentication (``--app-name basic-auth``; ``env`` gives MLFLOW_AUTH_CONFIG_PATH and
    MLFLOW_AUTH_ADMIN_PASSWORD). Returns its URI and process once ``/health`` answers."""
    folder.mkdir(parents=True, exist_ok=True)
    port = port or free_port()
    mlflow = Path(sys.executable).with_name("mlflow")
    command = [
        str(mlflow), "server", "--host", host, "--port", str(port),
        "--backend-store-uri", backend,
        "--artifacts-destination", str(folder / "artifacts"),
        "--workers", str(workers),
    ]
    if basic_auth:
        command += ["--app-name", "basic-auth"]
        needed = ("MLFLOW_AUTH_CONFIG_PATH", "MLFLOW_FLASK_SERVER_SECRET_KEY")
        missing = [k for k in needed if not env.get(k) and not os.environ.get(k)]
        if missing:
            raise ServerError(f"mlflow server --app-name basic-auth needs {', '.join(missing)}")
    process = start_process(
        command, folder / "server.log", {**os.environ, "MLFLOW_DISABLE_TELEMETRY": "true", **env}
    )
    uri = f"http://{host}:{port}"

    def healthy() -> bool:
        log = process.tail(20_000)
        if not process.alive() or "MlflowException" in log:  # uvicorn respawns failing workers
            lines = [line for line in log.splitlines() if "Exception" in line] or [log[-300:]]
            raise ServerError(f"mlflow server failed: {lines[-1].strip()}")
        return http_ok(f"{uri}/health")

    try:
        wait_for(healthy, 120, "mlflow server /health")
    except BaseException:
        process.stop()
        raise
    return uri, process


def ray_head(folder: Path, env: Mapping[str, str], num_cpus: int = 2) -> tuple[str, Process]:
    """``ray start --head --block`` on 127.0.0.1 with token authentication (``env``:
    RAY_AUTH_TOKEN_PATH), its session files under ``folder``; returns the cluster address
    and the process (SIGTERM to it stops the node's processes)."""
    folder.mkdir(parents=True, exist_ok=True)
    port = free_port()
    ray = Path(sys.executable).with_name("ray")
    command = [
        str(ray), "start", "--head", "--block", "--port", str(port),
        "--num-cpus", str(num_cpus), "--include-dashboard", "false",
        "--temp-dir", str(folder), "--disable-usage-stats",
    ]
    env = {**os.environ, **LOOPBACK_RAY, **env}
    process = start_process(command, folder / "head.log", env)
    address = f"127.0.0.1:{port}"

    def ready() -> bool:
        if not process.alive():
            raise ServerError(f"ray start exited: {process.tail(800)}")
        return "Ray runtime started" in process.tail(100_000)

    try:
        wait_for(ready, 180, "ray start --head")
    except BaseException:
        process.stop()
        raise
    return address, process


#: Ray binds to the machine's address unless told its nodes are on one host (this variable,
#: despite its name, makes Linux nodes use 127.0.0.1 too): for one-machine clusters and tests
LOOPBACK_RAY = {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m adapt.local_servers", description=__doc__)
    sub = parser.add_subparsers(dest="server", required=True)
    pg = sub.add_parser("postgres", help="a local PostgreSQL for studies and MLflow (foreground)")
    pg.add_argument("--dir", default="postgres", help="data, socket and log folder")
    pg.add_argument("--port", type=int, default=int(os.environ.get("PG_PORT", 5432)))
    pg.add_argument("--role", default="adapt")
    args = parser.parse_args(argv)
    try:
        server = Postgres(Path(args.dir), port=args.port)
        server.start()
        server.create_role(args.role, None, ("optuna", "mlflow"))
    except ServerError as error:
        print(f"error: {error}", file=sys.stderr)
        sys.exit(2)
    optuna_url = server.url(args.role, "optuna", socket=True)
    print(
        f"PostgreSQL {server.data} on {server.socket_dir} (this OS user, no password) and "
        f"{server.host}:{server.port} (password of role {args.role}: ALTER ROLE ... PASSWORD)\n"
        f"  export ADAPT_SWEEP_STORAGE='{optuna_url}'\n"
        f"  make mlflow-server MLFLOW_BACKEND='{server.url(args.role, 'mlflow', socket=True)}'\n"
        "Ctrl-C stops the server.",
        flush=True,
    )
    try:
        while (server.data / "postmaster.pid").exists():
            time.sleep(1)
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not stop the stop
        server.stop()
        print("PostgreSQL stopped", file=sys.stderr)


if __name__ == "__main__":
    main()
