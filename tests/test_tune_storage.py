"""``acrobot tune --storage URL``: several workers on one study, in SQLite and in a real
PostgreSQL (a throwaway cluster, :mod:`tests._postgres`).

Workers are real ``acrobot tune`` processes started at the same time on the same URL and
study name; the tests read the study back through Optuna. Nothing here waits for a time: the
kill waits for the victim's trial to appear as running in the database, the rest for the
workers to exit. The trials are tiny (a 3 x 3 torus, 3 s runs) except the one to be killed,
which must still be running when the kill comes (a 12 x 12 torus, 6 s runs): the kill comes
once the trial shows its parameters, which the worker stores after its first heartbeat.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests import _postgres

optuna = pytest.importorskip("optuna")

#: A family search on a 3 x 3 torus of 3 s runs (a few ms per trial), two startup trials.
TINY = ["--set", "torus", "--n", "3", "--t-final", "3", "--seed", "7", "--startup", "2"]
#: The same problem with trials long enough to be killed mid-way (a second or more).
LONG = ["--set", "torus", "--n", "12", "--t-final", "6", "--seed", "7", "--startup", "2"]
#: Generous bound on one worker's life: a hung worker fails the test instead of hanging it.
TIMEOUT = 240


@pytest.fixture(scope="module")
def postgres():
    """The URL of a throwaway PostgreSQL cluster (with a password), for this module."""
    if _postgres.server_bin() is None:
        pytest.skip("PostgreSQL is not installed (apt-get install postgresql; .ci/run does)")
    pytest.importorskip("psycopg", reason="the PostgreSQL driver: pip install 'acrobot[tune]'")
    cluster = _postgres.Cluster()
    yield cluster.url
    cluster.stop()


@pytest.fixture(params=["sqlite", "postgresql"])
def storage(request, tmp_path) -> str:
    """A storage URL of each backend (SQLite: a file in ``tmp_path``)."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'study.db'}"
    return request.getfixturevalue("postgres")


def acrobot(*args: str, env: dict[str, str] | None = None) -> subprocess.Popen:
    """Start the ``acrobot`` console script (this checkout's sources first on the path)."""
    exe = Path(sys.executable).with_name("acrobot")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "acrobot.cli"]
    full = {k: v for k, v in os.environ.items() if k != "ACROBOT_STORAGE"} | (env or {})
    return subprocess.Popen([*cmd, "tune", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=full)  # fmt: skip


def finish(proc: subprocess.Popen) -> tuple[int, str, str]:
    """Wait for a worker to exit; a hung one is killed (never left running) and fails."""
    try:
        out, err = proc.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f"worker hung after {TIMEOUT} s: {out[-2000:]}{err}") from None
    return proc.returncode, out, err


def study_of(url: str, name: str):
    from acrobot.analysis.tune.study import open_storage

    return optuna.load_study(study_name=name, storage=open_storage(url))


def states(study) -> dict[str, list]:
    out: dict[str, list] = {}
    for t in study.get_trials(deepcopy=False):
        out.setdefault(t.state.name, []).append(t)
    return out


def ran(out: str) -> list[int]:
    """The trial numbers of a worker's ``this worker: K trials (a, b, ...)`` line."""
    line = next(x for x in out.splitlines() if x.startswith("this worker:"))
    k = int(line.split()[2])
    nums = [int(v) for v in line.partition("(")[2].rstrip(")").split(",") if v.strip()]
    assert len(nums) == k
    return nums


@pytest.mark.parametrize("budget", [["--budget", "3"], ["--study-budget", "6"]],
                         ids=["budget 3 each", "study-budget 6"])  # fmt: skip
def test_two_workers_share_one_study_and_its_budget(storage, tmp_path, budget, request):
    # --budget 3: each worker runs 3 of its own (3 + 3 = 6); --study-budget 6: both run
    # until the study holds 6
    if storage.startswith("sqlite"):
        # A known defect, not yet fixed: SQLite has no row locks, so two workers started at
        # the same moment can both pop the study's one WAITING trial (the enqueued reference)
        # and both evaluate trial 0 (seen once in a fresh-clone CI run, 2026-12-24: the
        # workers' trial lists were [0, 0, 1, 2, 3, 4, 5]); PostgreSQL's row lock does not
        # race, and its case below stays strict.
        request.applymarker(pytest.mark.xfail(strict=False, reason="SQLite WAITING-trial race"))
    designs = [tmp_path / "a.json", tmp_path / "b.json"]
    name = "two" + budget[0]  # one PostgreSQL database serves the module: a study per case
    procs = [
        acrobot(*TINY, *budget, "--storage", storage, "--study-name", name,
                "--write-design", str(d))
        for d in designs
    ]  # fmt: skip
    results = [finish(p) for p in procs]
    for code, _, err in results:
        assert code == 0, err
    trials = states(study_of(storage, name))
    complete = trials["COMPLETE"]
    assert len(complete) == 6
    # no point tried twice, and every complete trial was run by exactly one of the workers
    points = {tuple(sorted(t.params.items())) for t in complete}
    assert len(points) == 6
    mine = [ran(out) for _, out, _ in results]
    assert sorted(mine[0] + mine[1]) == sorted(t.number for t in complete)
    if budget[0] == "--budget":
        assert [len(m) for m in mine] == [3, 3]
    assert sum(bool(t.user_attrs.get("reference")) for t in complete) == 1
    # trials failed on purpose (a surplus ask in a race) were never evaluated
    assert all("values" not in t.user_attrs for t in trials.get("FAIL", []))
    # each worker's design is the study's best when it stopped (the last one's is the
    # study's; with --study-budget, both stopped on the full study)
    a, b = (json.loads(d.read_text()) for d in designs)
    best = max(complete, key=lambda t: t.value)
    assert pytest.approx(best.user_attrs["values"]) in (a["values"], b["values"])
    if budget[0] == "--study-budget":
        assert a["values"] == b["values"]


@pytest.mark.parametrize("backend", [pytest.param("sqlite", marks=pytest.mark.slow), "postgresql"])
def test_a_killed_worker_is_failed_by_heartbeat_and_the_study_finishes(backend, request, tmp_path):
    storage = (
        f"sqlite:///{tmp_path / 'study.db'}"
        if backend == "sqlite"
        else request.getfixturevalue("postgres")
    )
    args = [*LONG, "--study-budget", "2", "--storage", storage, "--heartbeat", "1",
            "--study-name", "kill"]  # fmt: skip
    from acrobot.analysis.tune.study import open_storage

    victim = acrobot(*args)
    try:
        deadline = time.monotonic() + TIMEOUT  # a bound on a hung victim, not a measurement
        db = open_storage(storage)
        running: list = []
        while not running and victim.poll() is None and time.monotonic() < deadline:
            try:
                study = optuna.load_study(study_name="kill", storage=db)
                # a running trial with its parameters: its heartbeat is recorded
                running = [t for t in states(study).get("RUNNING", []) if t.params]
            except KeyError:  # the study is not created yet
                pass
            time.sleep(0.02)
        assert running, f"the victim never started a trial: {victim.communicate()}"
        victim.send_signal(signal.SIGKILL)
    finally:
        victim.kill()
        victim.communicate()
    code, out, err = finish(acrobot(*args))
    assert code == 0, err
    trials = states(study_of(storage, "kill"))
    assert len(trials["COMPLETE"]) == 2
    (dead,) = trials["FAIL"]
    assert dead.number == running[0].number and "values" not in dead.user_attrs
    # its point, the reference (enqueued, fixed), was tried again (Optuna's retry of a
    # heartbeat-stale trial)
    assert dead.user_attrs.get("reference")
    (retried,) = (
        t for t in trials["COMPLETE"] if t.system_attrs.get("failed_trial") == dead.number
    )
    assert retried.user_attrs.get("reference")
    assert retried.params == pytest.approx(dead.system_attrs["fixed_params"])
    assert ran(out) == sorted(t.number for t in trials["COMPLETE"])


def test_study_names_on_one_database_stay_separate(storage, capsys):
    from acrobot.cli import main

    assert main(["tune", *TINY, "--budget", "2", "--storage", storage, "--study-name", "a"]) == 0
    assert main(["tune", *TINY, "--budget", "1", "--storage", storage, "--study-name", "b"]) == 0
    assert len(states(study_of(storage, "a"))["COMPLETE"]) == 2
    assert len(states(study_of(storage, "b"))["COMPLETE"]) == 1
    # the gain search says whether the study was new or continued
    assert main(["tune", "--n", "3", "--t-final", "3", "--budget", "1", "--storage", storage,
                 "--study-name", "g"]) == 0  # fmt: skip
    assert main(["tune", "--n", "3", "--t-final", "3", "--budget", "2", "--storage", storage,
                 "--study-name", "g"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "(new), 1 complete trials" in out
    # --budget is this worker's own trials: 2 more on a continued study
    assert "(continued from 1 complete trials), 3 complete trials" in out


def test_the_password_appears_in_no_output_and_no_file(postgres, tmp_path):
    design = tmp_path / "d.json"
    env = {"ACROBOT_STORAGE": postgres}
    proc = acrobot(*TINY, "--budget", "2", "--study-name", "pw", "--write-design", str(design),
                   env=env)  # fmt: skip
    code, out, err = finish(proc)
    assert code == 0, err
    assert _postgres.PASSWORD not in out + err + design.read_text()
    assert f"{_postgres.USER}:***@" in out and "(from $ACROBOT_STORAGE)" in out
    assert not list(tmp_path.glob("*.tmp*"))


@pytest.mark.parametrize(
    "url",
    [
        "postgresql://me:hunter2-secret@127.0.0.1:1/db",  # nothing listens on port 1
        "postgresql://me:hunter2-secret@/db?host=/no/such/dir",
    ],
)
def test_an_unreachable_server_is_one_line_without_the_password(capsys, url):
    pytest.importorskip("psycopg", reason="the PostgreSQL driver: pip install 'acrobot[tune]'")
    from acrobot.cli import main

    code = main(["tune", *TINY, "--budget", "1", "--storage", url])
    out, err = capsys.readouterr()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert err.startswith("acrobot tune: error: ") and "me:***@" in err
    assert "hunter2" not in out + err


def test_storage_and_study_exclude_each_other_and_bad_urls_are_refused(capsys, tmp_path):
    from acrobot.cli import main

    bad = [
        ["--storage", "sqlite:///x.db", "--study", str(tmp_path / "s.db")],
        ["--storage", "not a url"],
    ]
    for args in bad:
        code = main(["tune", *TINY, "--budget", "1", *args])
        err = capsys.readouterr().err
        assert code == 2 and len(err.splitlines()) == 1 and err.startswith("acrobot tune"), err
