"""Output folders never lose a user's file; a study store has one writer, refuses a corrupt or
read-only store and a changed study before any work; workers die with their parent; Ctrl-C is
one line; Dask addresses are checked; sizes over the limits need --yes (issue 18, parts 1, 2
and 7). docs/reference/output-folders-and-stores.md describes the rules tested here."""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from tests.cli_runner import run_truthsim
from tests.test_study_run import TINY
from truthsim import cli
from truthsim.errors import ConfigError
from truthsim.output.files import (
    OUTPUT_MARKER,
    check_output_folder,
    output_folder,
    prepare_output_folder,
    read_marker,
)
from truthsim.pipeline.budget import SizeError, check_size, suite_size
from truthsim.pipeline.inputs import maneuver_files, vehicle_files
from truthsim.pipeline.suite import suite_from_mapping
from truthsim.study import execute, run_study, study_from_mapping
from truthsim.study.execute import check_dask_address, check_study_size
from truthsim.study.store import LOCK_NAME, STORE_FILES, STORE_NAME, RunStore, StoreLock

#: one point, one seed, one observer on the linear truth: a second or two
SMALL = {
    "name": "small",
    "truth": "linear-single-track",
    "vehicle": "paper-sedan",
    "maneuver": {"type": "step-steer", "duration_s": 1, "steering_wheel_angle_deg": 10},
    "observers": ["fixed-ekf"],
    "seeds": 1,
    "factors": {"speed_kph": [60]},
    "report": {"bootstrap_samples": 100},
}
#: eight points of 3 s on the 7-DOF truth: long enough to be killed while it runs
SLOW = {**TINY, "name": "slow"}
SUITE = {
    "name": "tiny",
    "truth": "linear-single-track",
    "vehicle": "paper-sedan",
    "seeds": [1],
    "observers": ["fixed-ekf"],
    "cases": [{"name": "sine", "maneuver": {"type": "sine-passing", "duration_s": 1.5}}],
}
ROOT = os.geteuid() == 0  # file modes do not stop root


def truthsim_command(*args: str) -> list[str]:
    script = shutil.which("truthsim")
    return [script, *args] if script else [sys.executable, "-m", "truthsim.cli", *args]


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """The command line in this process (tests/cli_runner.py)."""
    return run_truthsim(*args, cwd=cwd)


def files_below(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def stage(out: Path, names: dict[str, str], **options) -> None:
    """One run into ``out`` that writes ``names`` (path -> text)."""
    options.setdefault("kind", "bench")
    with output_folder(out, **options) as staging:
        for name, text in names.items():
            (staging / name).parent.mkdir(parents=True, exist_ok=True)
            (staging / name).write_text(text)


def write_study(folder: Path, data: dict, name: str = "study.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# ------------------------------------------------------------------ 1. output folders


def test_the_marker_lists_what_a_run_wrote_and_the_next_run_deletes_only_those(tmp_path):
    out = tmp_path / "out"
    stage(out, {"results.csv": "1", "figures/a.png": "a", "timeseries/c/seed-1/log.csv": "x"})
    assert read_marker(out).files == {"results.csv", "figures/a.png", "timeseries/c/seed-1/log.csv"}
    (out / "notes.md").write_text("mine")  # the user's file beside the outputs
    (out / "figures" / "my-plot.png").write_text("mine too")
    stage(out, {"results.csv": "2", "figures/b.png": "b"})
    assert files_below(out) == [
        OUTPUT_MARKER, "figures/b.png", "figures/my-plot.png", "notes.md", "results.csv"
    ]  # fmt: skip
    assert (out / "results.csv").read_text() == "2"
    assert read_marker(out).files == {"results.csv", "figures/b.png"}


def test_force_writes_into_a_users_folder_without_adopting_its_files(tmp_path):
    """The issue's second data loss: study --force into a user's folder, then a run without
    --force: the user's files stay through both."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    with pytest.raises(ConfigError, match="did not write.*--force"):
        stage(mine, {"results.csv": "1"})
    stage(mine, {"results.csv": "1"}, force=True)
    stage(mine, {"results.md": "2"})  # no --force: the folder is now marked
    assert files_below(mine) == [OUTPUT_MARKER, "results.md", "thesis.tex"]
    assert (mine / "thesis.tex").read_text() == "precious"


@pytest.mark.parametrize("force", [False, True])
def test_a_users_file_of_an_outputs_name_is_replaced_only_with_force(tmp_path, force):
    out = tmp_path / "out"
    stage(out, {"results.csv": "1"})
    (out / "results.md").write_text("the user's own")
    if force:
        stage(out, {"results.csv": "2", "results.md": "truthsim's"}, force=True)
        assert (out / "results.md").read_text() == "truthsim's"
    else:
        with pytest.raises(ConfigError, match="results.md was not written by truthsim"):
            stage(out, {"results.csv": "2", "results.md": "truthsim's"})
        assert (out / "results.md").read_text() == "the user's own"
        assert (out / "results.csv").read_text() == "1"  # the failed run changed nothing


@pytest.mark.parametrize(
    ("first", "second"),
    [("study", "estimate"), ("bench", "estimate"), ("estimate", "bench"), ("study", "bench")],
)
def test_another_kind_of_runs_outputs_are_replaced_only_with_force(tmp_path, first, second):
    out = tmp_path / "out"
    stage(out, {"runs.sqlite": "store"}, kind=first)
    with pytest.raises(ConfigError, match=f"outputs of a truthsim {first} run"):
        stage(out, {"a.csv": "1"}, kind=second)
    assert files_below(out) == [OUTPUT_MARKER, "runs.sqlite"]


def test_a_failed_run_leaves_the_folder_as_it_was(tmp_path):
    out = tmp_path / "out"
    stage(out, {"results.csv": "1"})
    with pytest.raises(RuntimeError), output_folder(out, kind="bench") as staging:
        (staging / "results.csv").write_text("half")
        raise RuntimeError("the run failed")
    assert files_below(out) == [OUTPUT_MARKER, "results.csv"]
    assert (out / "results.csv").read_text() == "1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging folder left


def test_an_older_truthsims_marker_is_refused_without_force(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / OUTPUT_MARKER).write_text("written by truthsim; replaced by its next run\n")
    (out / "results.csv").write_text("old")
    with pytest.raises(ConfigError, match="older truthsim that did not list its files"):
        stage(out, {"results.csv": "new"})


@pytest.mark.parametrize(
    "input_name",
    ["log.csv", "channels.yaml", "car.yaml", "suite.yaml", "study.yaml", "trace.csv",
     "tyres/front.tir", "deep/er/log.parquet"],
)  # fmt: skip
def test_an_out_holding_an_input_of_the_run_is_refused_even_with_force(tmp_path, input_name):
    out = tmp_path / "out"
    path = out / input_name
    path.parent.mkdir(parents=True)
    path.write_text("input")
    for force in (False, True):
        with pytest.raises(ConfigError, match=f"holds {path}, an input of this run"):
            check_output_folder(out, kind="estimate", force=force, inputs=[path])
    with pytest.raises(ConfigError, match="an input of this run"):
        prepare_output_folder(out, kind="study", files=["runs.sqlite"], force=True,
                              inputs=[path])  # fmt: skip
    assert files_below(out) == [input_name]


def test_the_inputs_of_a_study_are_its_vehicle_tyres_and_traces(tmp_path):
    from truthsim.vehicle import BUILTIN_DIR

    car = tmp_path / "car.yaml"
    car.write_text((BUILTIN_DIR / "paper-sedan.yaml").read_text())
    files = vehicle_files("car.yaml", tmp_path)
    assert files[0] == car.resolve()
    assert [p.suffix for p in files[1:]] == [".tir", ".tir"]
    trace = tmp_path / "trace.csv"
    trace.write_text("time_s,steering_wheel_angle_deg,speed_kph\n0,0,80\n1,10,80\n")
    spec = {"type": "steering-trace", "file": "trace.csv"}
    assert maneuver_files(spec, tmp_path) == [trace.resolve()]
    study = study_from_mapping(dict(SMALL, vehicle="car.yaml", maneuver=spec), tmp_path / "s.yaml")
    assert study.input_files() == [car.resolve(), *files[1:], trace.resolve()]


@pytest.mark.slow
def test_bench_then_estimate_into_the_same_folder_keeps_the_log(tmp_path):
    """The issue's first data loss: the estimate's --out holds its own input log."""
    suite = tmp_path / "tiny.yaml"
    suite.write_text(yaml.safe_dump(SUITE, sort_keys=False))
    assert cli.main(["bench", "--suite", str(suite), "--out", str(tmp_path / "lb"),
                     "--no-figures", "--quiet"]) == 0  # fmt: skip
    before = files_below(tmp_path / "lb")
    log = tmp_path / "lb/timeseries/sine/seed-1/log_and_truth.csv"
    for force in ([], ["--force"]):
        assert (
            cli.main(
                [
                    "estimate",
                    "--log",
                    str(log),
                    "--vehicle",
                    "paper-sedan",
                    "--observer",
                    "fixed-ekf",
                    "--out",
                    str(tmp_path / "lb"),
                    "--quiet",
                    *force,
                ]
            )
            == 2
        )
    assert files_below(tmp_path / "lb") == before


@pytest.mark.slow
def test_study_force_then_estimate_keeps_the_users_files_and_the_store(tmp_path):
    """The issue's second data loss end to end, through the script."""
    study = write_study(tmp_path, SMALL)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    refused = run_cli("study", str(study), "--out", "mine", "--no-figures", "--quiet",
                      cwd=tmp_path)  # fmt: skip
    assert refused.returncode == 2 and "--force" in refused.stderr
    done = run_cli("study", str(study), "--out", "mine", "--force", "--no-figures", "--quiet",
                   cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert run_cli("simulate", "--maneuver", "sine-passing", "-p", "duration_s=1", "--out",
                   "log.csv", "--quiet", cwd=tmp_path).returncode == 0  # fmt: skip
    estimate = run_cli("estimate", "--log", "log.csv", "--vehicle", "paper-sedan", "--observer",
                       "fixed-ekf", "--out", "mine", "--quiet", cwd=tmp_path)  # fmt: skip
    assert estimate.returncode == 2
    assert "holds the outputs of a truthsim study run" in estimate.stderr
    assert len(estimate.stderr.strip().splitlines()) == 1
    assert {"thesis.tex", STORE_NAME, "results.csv"} <= set(files_below(mine))
    again = run_cli("study", str(study), "--out", "mine", "--no-figures", "--quiet",
                    cwd=tmp_path)  # fmt: skip
    assert again.returncode == 0, again.stderr
    assert "0 points run, 1 resumed" in again.stdout
    assert (mine / "thesis.tex").read_text() == "precious"


# ------------------------------------------------------------------ 2. the study store


def test_a_second_writer_is_refused_with_the_owners_pid_and_host(tmp_path):
    with StoreLock(tmp_path):
        with pytest.raises(ConfigError, match=rf"another truthsim study .*process {os.getpid()} "
                                              rf"on {socket.gethostname()}"):  # fmt: skip
            StoreLock(tmp_path).acquire()
    assert not (tmp_path / LOCK_NAME).exists()
    StoreLock(tmp_path).acquire().release()  # free again


def test_a_study_refuses_a_locked_store_before_any_work(tmp_path, monkeypatch):
    out = tmp_path / "out"
    with StoreLock(prepare_output_folder(out, kind="study", files=STORE_FILES)):
        monkeypatch.setattr(execute, "run_point", lambda *a: pytest.fail("a point ran"))
        with pytest.raises(ConfigError, match="another truthsim study is writing this store"):
            run_study(study_from_mapping(SMALL), out, workers=1)


@pytest.mark.parametrize(
    ("owner", "taken_over"),
    [("dead", True), ("alive", False), ("other-host", False), ("garbage", False)],
)
def test_a_stale_lock_is_taken_over_only_when_its_process_is_gone_from_this_host(
    tmp_path, owner, taken_over
):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    text = {
        "dead": f"{dead.pid} {socket.gethostname()} 2026-01-01 00:00:00",
        "alive": f"{os.getppid()} {socket.gethostname()} 2026-01-01 00:00:00",
        "other-host": f"{dead.pid} another-host.example 2026-01-01 00:00:00",
        "garbage": "not a lock",
    }[owner]
    (tmp_path / LOCK_NAME).write_text(text)
    if taken_over:
        lock = StoreLock(tmp_path).acquire()
        assert (tmp_path / LOCK_NAME).read_text().split()[0] == str(os.getpid())
        lock.release()
    else:
        with pytest.raises(ConfigError, match="another truthsim study is writing"):
            StoreLock(tmp_path).acquire()
        assert (tmp_path / LOCK_NAME).read_text() == text


def _store_with_points(path: Path, count: int) -> None:
    from truthsim.study.run import PointResult

    store = RunStore.open(path, "s", "f", restart=False)
    for i in range(count):
        row = {"study": "s", "point": f"p{i:04d}", "value": "x" * 3000}
        store.add(PointResult(i, f"key{i}", [row], [], {}, 1.0))
    store.close()


@pytest.mark.parametrize("damage", ["garbage file", "corrupt page", "truncated"])
def test_a_corrupt_store_is_one_line_before_any_work(tmp_path, damage):
    path = tmp_path / STORE_NAME
    if damage == "garbage file":
        path.write_bytes(b"this is not a database" * 100)
    else:
        _store_with_points(path, 40)
        data = bytearray(path.read_bytes())
        if damage == "corrupt page":
            data[3 * 4096 : 3 * 4096 + 2000] = os.urandom(2000)
        else:
            data = data[: len(data) // 2]
        path.write_bytes(bytes(data))

    def open_and_read() -> None:
        store = RunStore.open(path, "s", "f", restart=False)
        try:
            store.results()  # damage the quick check missed is found here: still one line
        finally:
            store.close()

    with pytest.raises(
        ConfigError, match=r"(not a truthsim run store or corrupt|a stored point cannot be "
        r"read).*--restart"
    ):  # fmt: skip
        open_and_read()
    RunStore.open(path, "s", "f", restart=True).close()  # --restart starts afresh


@pytest.mark.skipif(ROOT, reason="file modes do not stop root")
@pytest.mark.parametrize("what", ["store", "folder"])
def test_a_read_only_store_or_folder_is_one_line_before_any_work(tmp_path, what, monkeypatch):
    out = tmp_path / "out"
    prepare_output_folder(out, kind="study", files=[STORE_NAME])
    _store_with_points(out / STORE_NAME, 0)
    target = out / STORE_NAME if what == "store" else out
    target.chmod(0o444 if what == "store" else 0o555)
    monkeypatch.setattr(execute, "run_point", lambda *a: pytest.fail("a point ran"))
    try:
        with pytest.raises(ConfigError, match="cannot (write the run store|create the store's "
                                              "lock|write into it)"):  # fmt: skip
            run_study(study_from_mapping(SMALL), out, workers=1)
    finally:
        target.chmod(0o755)


def test_a_store_sqlite_cannot_write_is_one_line_before_any_work(tmp_path, monkeypatch):
    """As the file-mode test, where file modes do not stop the user (root): SQLite opens
    the store read-only and refuses the first write."""
    from truthsim.study import store as store_module

    out = tmp_path / "out"
    prepare_output_folder(out, kind="study", files=STORE_FILES)
    _store_with_points(out / STORE_NAME, 2)
    connect = sqlite3.connect

    def read_only(path, **options):
        return connect(f"file:{path}?mode=ro", uri=True, **options)

    monkeypatch.setattr(store_module.sqlite3, "connect", read_only)
    monkeypatch.setattr(execute, "run_point", lambda *a: pytest.fail("a point ran"))
    with pytest.raises(ConfigError, match=r"cannot write the run store \(attempt to write a "
                                          r"readonly database\)"):  # fmt: skip
        run_study(study_from_mapping(SMALL), out, workers=1)
    assert not (out / LOCK_NAME).exists()


def test_an_edited_vehicle_file_or_a_renamed_study_refuses_to_resume_naming_it(tmp_path):
    from truthsim.vehicle import BUILTIN_DIR

    car = tmp_path / "car.yaml"
    car.write_text((BUILTIN_DIR / "paper-sedan.yaml").read_text())
    study = study_from_mapping(dict(SMALL, vehicle="car.yaml"), tmp_path / "s.yaml")
    store = tmp_path / STORE_NAME
    RunStore.open(store, study.name, study.fingerprint(), restart=False,
                  parts=study.fingerprint_parts()).close()  # fmt: skip
    assert "file car.yaml" in study.fingerprint_parts()
    before = study.fingerprint()
    text = car.read_text()
    mass = next(line for line in text.splitlines() if line.startswith("mass:"))
    car.write_text(text.replace(mass, "mass: 2800.0"))
    edited = study_from_mapping(dict(SMALL, vehicle="car.yaml"), tmp_path / "s.yaml")
    assert edited.fingerprint() != before
    with pytest.raises(ConfigError, match=r"car\.yaml changed since.*--restart"):
        RunStore.open(store, edited.name, edited.fingerprint(), restart=False,
                      parts=edited.fingerprint_parts())  # fmt: skip
    car.write_text(text)
    renamed = study_from_mapping(dict(SMALL, vehicle="car.yaml", name="other"), tmp_path / "s.yaml")
    with pytest.raises(ConfigError, match=r"renamed since \('small', now 'other'"):
        RunStore.open(store, renamed.name, renamed.fingerprint(), restart=False,
                      parts=renamed.fingerprint_parts())  # fmt: skip
    RunStore.open(store, study.name, study.fingerprint(), restart=False,
                  parts=study.fingerprint_parts()).close()  # fmt: skip  # as it was: resumes


def test_an_edited_tyre_file_changes_the_fingerprint(tmp_path):
    from truthsim.vehicle import BUILTIN_DIR

    car = yaml.safe_load((BUILTIN_DIR / "paper-sedan.yaml").read_text())
    tyre = Path(vehicle_files("paper-sedan", tmp_path)[1])
    (tmp_path / "front.tir").write_text(tyre.read_text())
    car["two_track"]["tyre_front"] = "front.tir"
    (tmp_path / "car.yaml").write_text(yaml.safe_dump(car))
    study = study_from_mapping(dict(SMALL, vehicle="car.yaml"), tmp_path / "s.yaml")
    before = study.fingerprint_parts()
    (tmp_path / "front.tir").write_text(tyre.read_text() + "\n$ edited\n")
    after = study.fingerprint_parts()
    assert [name for name in before if before[name] != after[name]] == ["file front.tir"]


@pytest.mark.parametrize(
    "address",
    ["http://x", "", "tcp://", "tcp://host", "tcp://host:0", "tcp://host:70000", "local2",
     "tcp://a b:80", "inproc://x"],
)  # fmt: skip
def test_a_bad_dask_address_is_one_line_at_once(address, tmp_path):
    with pytest.raises(ConfigError, match="expected 'local' .* tcp://HOST:PORT"):
        check_dask_address(address)
    started = time.perf_counter()
    assert cli.main(["study", str(write_study(tmp_path, SMALL)), "--dask", address,
                     "--out", str(tmp_path / "out")]) == 2  # fmt: skip
    assert time.perf_counter() - started < 5 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("server", ["silent", "garbage", "closes"])
def test_a_tcp_server_that_is_not_a_scheduler_gives_up_within_the_timeout(
    server, monkeypatch, tmp_path
):
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(4)
    held = []

    def serve() -> None:
        while True:
            try:
                connection, _ = listener.accept()
            except OSError:
                return
            held.append(connection)
            if server == "garbage":
                connection.sendall(b"HTTP/1.0 200 OK\r\n\r\nhello" * 10)
            elif server == "closes":
                connection.close()

    threading.Thread(target=serve, daemon=True).start()
    pytest.importorskip("distributed.comm")  # imported before the clock starts
    monkeypatch.setattr(execute, "DASK_CONNECT_TIMEOUT_S", 2.0)
    monkeypatch.setattr(execute, "run_point", lambda *a: pytest.fail("a point ran"))
    address = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
    started = time.perf_counter()
    try:
        with pytest.raises(ConfigError, match=f"--dask {address}: (no Dask scheduler|cannot "
                                              "reach|the server there)"):  # fmt: skip
            run_study(study_from_mapping(SMALL), tmp_path / "out", dask=address)
    finally:
        listener.close()
    assert time.perf_counter() - started < 2.0 + 3.0
    assert not (tmp_path / "out").exists()


def test_workers_are_capped_at_the_cores_with_a_note(monkeypatch):
    notes = []
    monkeypatch.setattr(execute, "default_workers", lambda: 2)
    result = run_study(study_from_mapping(SMALL), workers=1000, note=notes.append)
    assert notes == ["--workers 1000: this machine has 2 cores; using 2"]
    assert result.executor == "1 process"  # one point runs in this process


@pytest.mark.slow
def test_dask_local_leaves_no_scratch_space(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setenv("TMPDIR", str(scratch))
    monkeypatch.setattr("tempfile.tempdir", None)
    run_study(study_from_mapping(dict(SMALL, factors={"speed_kph": [60, 80]})),
              tmp_path / "out", dask="local", workers=2)  # fmt: skip
    assert list(scratch.iterdir()) == []
    assert files_below(tmp_path / "out") == [OUTPUT_MARKER, STORE_NAME]


def _start_slow_study(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    study = write_study(tmp_path, SLOW)
    out = tmp_path / "out"
    command = truthsim_command("study", str(study), "--out", str(out), "--workers", "2",
                               "--no-figures", "--quiet")  # fmt: skip
    # SIGINT as a terminal's foreground job has it: a test run started in the background of a
    # non-interactive shell (``cmd &``) inherits SIGINT ignored, and Python then keeps it so
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True, preexec_fn=_default_sigint)  # fmt: skip
    return process, out


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _stored(out: Path) -> int:
    try:
        with sqlite3.connect(out / STORE_NAME) as connection:
            return connection.execute("select count(*) from points").fetchone()[0]
    except sqlite3.Error:
        return 0


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def _gone(pids: list[int]) -> bool:
    """Whether none of ``pids`` runs (a zombie, ended but not yet reaped, holds no memory)."""
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state not in ("Z", "X"):
            return False
    return True


def _wait_for(condition, seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.1)
    return False


@pytest.mark.slow
@pytest.mark.parametrize("when", ["workers starting", "a point stored"])
def test_sigkill_of_the_study_ends_its_workers_and_the_resource_tracker(tmp_path, when):
    process, out = _start_slow_study(tmp_path)
    try:
        if when == "workers starting":  # still importing the simulator
            assert _wait_for(lambda: len(_children(process.pid)) >= 3, 240), "no workers"
        else:
            assert _wait_for(lambda: _stored(out) >= 1, 240), "no point finished"
        children = _children(process.pid)
        assert len(children) >= 3  # two workers and the resource tracker
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
        assert _wait_for(lambda: _gone(children), 3)
    finally:
        os.killpg(process.pid, signal.SIGKILL) if process.poll() is None else None
    assert (out / LOCK_NAME).exists()  # left by the killed run, taken over by the next one
    assert StoreLock(out).acquire().path.read_text().split()[0] == str(os.getpid())


@pytest.mark.slow
def test_ctrl_c_is_one_line_with_the_points_stored_and_status_130(tmp_path):
    process, out = _start_slow_study(tmp_path)
    assert _wait_for(lambda: _stored(out) >= 1, 240), "no point finished"
    children = _children(process.pid)
    os.killpg(process.pid, signal.SIGINT)  # as the terminal sends it: to the whole group
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130
    stored = _stored(out)
    assert stderr.strip() == (
        f"truthsim study: interrupted; {stored} of 8 points stored, rerun to resume"
    )
    assert _wait_for(lambda: _gone(children), 15)
    assert not (out / LOCK_NAME).exists()


# ------------------------------------------------------------------ 7. size limits


def _study_error(tmp_path: Path, data: dict, *extra: str) -> None:
    """``truthsim study`` on ``data`` fails at once (exit status 2), writing nothing."""
    path = write_study(tmp_path, data)
    started = time.perf_counter()
    assert cli.main(["study", str(path), "--out", str(tmp_path / "out"), *extra]) == 2
    assert time.perf_counter() - started < 10
    assert not (tmp_path / "out").exists()


BIG_GRID = {
    "speed_kph": list(range(1, 101)),
    "target_lateral_acceleration_mu_g": [i / 100 for i in range(1, 101)],
    "road_friction": [i / 100 for i in range(1, 101)],
}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"design": {"type": "latin-hypercube", "points": 10**9, "seed": 1},
          "factors": {"speed_kph": {"min": 40, "max": 120}}},
         r"design.points = 1000000000: a design has at most 1,000,000 points"),
        ({"design": {"type": "random", "points": 10**7, "seed": 1},
          "factors": {"speed_kph": {"min": 40, "max": 120}}},
         r"design.points = 10000000: a design has at most"),
        ({"report": {"bootstrap_samples": 10**9}},
         r"report.bootstrap_samples = 1000000000: expected a whole number from 100 to 10,000"),
        ({"factors": {**BIG_GRID, "sensor_noise_scale": [1, 2]},
          "maneuver": {"type": "step-steer", "duration_s": 1}},
         r"factors: a grid of 2,000,000 points \(1 × 100 × 100 × 100 × 2\)"),
        ({"seeds": 10**12}, r"seeds = 1000000000000: expected a count of at most 1,000,000"),
    ],
)  # fmt: skip
def test_designs_too_big_to_build_are_refused_whatever_the_user_says(
    tmp_path, capsys, change, message
):
    _study_error(tmp_path, {**SMALL, **change}, "--yes")
    error = capsys.readouterr().err
    assert len(error.strip().splitlines()) == 1
    assert re.search(message, error), error


@pytest.mark.parametrize(
    ("change", "over"),
    [
        ({"factors": BIG_GRID, "maneuver": {"type": "step-steer", "duration_s": 1}},
         "1,000,000 truth runs"),
        ({"seeds": 1_000_000}, "1,000,000 truth runs"),
        ({"maneuver": {"type": "step-steer", "duration_s": 100_000,
                       "steering_wheel_angle_deg": 10}}, "10,000,001 samples in one run"),
        ({"sample_rate_hz": 1_000_000}, "1,000,001 samples in one run"),
        ({"seeds": 50, "factors": {"speed_kph": list(range(10, 130, 2))},
          "maneuver": {"type": "step-steer", "duration_s": 500, "steering_wheel_angle_deg": 10}},
         "1.5e+08 samples"),
    ],
)  # fmt: skip
def test_a_study_over_the_size_limits_needs_yes_and_says_how_big_and_how_long(
    tmp_path, capsys, change, over
):
    _study_error(tmp_path, {**SMALL, **change})
    error = capsys.readouterr().err
    assert len(error.strip().splitlines()) == 1
    assert "too big to start without --yes" in error and over in error, error
    assert "it would take about" in error
    study = study_from_mapping({**SMALL, **change}, tmp_path / "s.yaml")
    assert check_study_size(study, yes=True).over()  # --yes lets it through


def test_a_study_within_the_limits_passes_and_its_size_is_counted():
    study = study_from_mapping(dict(SMALL, seeds=3, factors={"speed_kph": [40, 60, 80]}))
    size = check_study_size(study)
    assert (size.runs, size.longest_run, size.samples, size.observers) == (9, 101, 909, 1)


@pytest.mark.parametrize(
    ("change", "over"),
    [({"sample_rate_hz": 1_000_000}, "1,500,001 samples in one run"),
     ({"cases": [{"name": "long", "maneuver": {"type": "sine-passing", "duration_s": 100_000}}]},
      "10,000,001 samples in one run")],
)  # fmt: skip
def test_a_bench_suite_over_the_size_limits_needs_yes(tmp_path, capsys, change, over):
    suite = {**SUITE, **change}
    path = tmp_path / "suite.yaml"
    path.write_text(yaml.safe_dump(suite, sort_keys=False))
    started = time.perf_counter()
    assert cli.main(["bench", "--suite", str(path), "--out", str(tmp_path / "out")]) == 2
    assert time.perf_counter() - started < 10
    error = capsys.readouterr().err
    assert "too big to start without --yes" in error and over in error, error
    size = suite_size(suite_from_mapping(suite, path))
    with pytest.raises(SizeError):
        check_size(size, what="suite", yes=False)
    check_size(size, what="suite", yes=True)
    assert not (tmp_path / "out").exists()


def test_the_api_run_suite_over_the_size_limits_needs_yes_true(tmp_path):
    import truthsim

    suite = {**SUITE, "sample_rate_hz": 1_000_000}
    started = time.perf_counter()
    with pytest.raises(SizeError, match=r"without yes=True: 1,500,001 samples in one run"):
        truthsim.run_suite(suite, out=tmp_path / "out")
    assert time.perf_counter() - started < 10
    assert not (tmp_path / "out").exists()


def test_an_older_truthsims_study_folder_is_taken_over_with_only_its_own_files(tmp_path):
    out = tmp_path / "old-study"
    (out / "figures").mkdir(parents=True)
    (out / OUTPUT_MARKER).write_text("written by truthsim; its next run adds to it\n")
    for name in (STORE_NAME, "results.csv", "figures/regime_map.png", "thesis.tex"):
        (out / name).write_text("x")
    with pytest.raises(ConfigError, match="outputs of a truthsim study run"):
        stage(out, {"fixed-ekf.csv": "1"}, kind="estimate")
    prepare_output_folder(out, kind="study", files=[*STORE_FILES, *execute.REPORT_FILES])
    owned = read_marker(out).files
    assert {STORE_NAME, "results.csv", "figures/regime_map.png"} <= owned
    assert "thesis.tex" not in owned


@pytest.mark.parametrize("which", ["spec", "vehicle", "trace"])
def test_simulate_refuses_to_write_its_log_over_an_input(tmp_path, capsys, which):
    from truthsim.vehicle import BUILTIN_DIR

    (tmp_path / "car.yaml").write_text((BUILTIN_DIR / "paper-sedan.yaml").read_text())
    (tmp_path / "trace.csv").write_text(
        "time_s,steering_wheel_angle_deg,speed_kph\n0,0,80\n1,5,80\n"
    )
    (tmp_path / "spec.yaml").write_text("type: steering-trace\nfile: trace.csv\n")
    target = {"spec": "spec.yaml", "vehicle": "car.yaml", "trace": "trace.csv"}[which]
    before = (tmp_path / target).read_text()
    spec, car = str(tmp_path / "spec.yaml"), str(tmp_path / "car.yaml")
    status = cli.main(
        ["simulate", "--maneuver", spec, "--vehicle", car, "--out", str(tmp_path / target)]
    )
    assert status == 2
    assert "is an input of this run" in capsys.readouterr().err
    assert (tmp_path / target).read_text() == before


def test_the_fingerprint_does_not_depend_on_where_the_study_file_lies(tmp_path):
    here = study_from_mapping(SMALL)  # relative to the working directory
    there = study_from_mapping(SMALL, tmp_path / "elsewhere" / "s.yaml")
    assert here.fingerprint_parts() == there.fingerprint_parts()
    assert "file paper-sedan.yaml" in here.fingerprint_parts()
