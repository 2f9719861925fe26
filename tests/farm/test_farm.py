# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""gkshot on a real Dask cluster on loopback, and as an OpenJD job: every
output equals the one-process run bit for bit; a killed worker's task is
retried elsewhere; re-runs do only what is missing; bad plans are refused
before any task runs. Run by ctest (tests/farm/CMakeLists.txt)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from gkshot.freshness import is_current, output_fingerprint, tasks_to_run
from gkshot.graph import build_graph
from gkshot.plan import load_plan

BIN = Path(os.environ["GKSHOT_BIN"])
GKSHOT = [sys.executable, "-m", "gkshot"]
FRAMES = range(1, 7)
SHOT = {"scene": "cloud-anim", "frames": "1-6", "spp": 4, "res": "24x16"}


def run(argv, **kwargs):
    return subprocess.run([str(a) for a in argv], capture_output=True, text=True,
                          **kwargs)


def same_pixels(a: Path, b: Path) -> bool:
    """oiiotool's diff with no tolerance: the same channels, the same bits."""
    result = run(["oiiotool", "--diff", "--fail", "0", "--warn", "0", a, b])
    return result.returncode == 0 and "PASS" in result.stdout


def write_plan(folder: Path, **changes) -> Path:
    plan = {**SHOT, "render": {"output": "render/shot.####.exr", "split_halves": True},
            "denoise": {"output": "dn/shot_dn.####.exr", "modifiers": {"frames": 1}}}
    plan.update(changes)
    path = folder / "plan.json"
    path.write_text(json.dumps(plan))
    return path


@pytest.fixture(scope="session")
def reference(tmp_path_factory) -> Path:
    """The shot as one gkrender --frames and one gkdenoise --frames process."""
    folder = tmp_path_factory.mktemp("reference")
    render = [BIN / "gkrender", "--scene", "cloud-anim", "--frames", "1-6", "--spp", "4",
              "--res", "24x16", "--threads", "2", "-q", "-o", folder / "shot.####.exr"]
    assert run(render).returncode == 0
    denoise = [BIN / "gkdenoise", folder / "shot.####.exr", "--denoise:frames=1", "-o",
               folder / "dn.####.exr", "--frames", "1-6", "-q"]
    assert run(denoise).returncode == 0
    return folder


def check_against_reference(folder: Path, reference: Path) -> None:
    for f in FRAMES:
        assert same_pixels(reference / f"shot.{f:04d}.exr",
                           folder / "render" / f"shot.{f:04d}.exr"), f"render {f}"
        assert same_pixels(reference / f"dn.{f:04d}.exr",
                           folder / "dn" / f"shot_dn.{f:04d}.exr"), f"denoise {f}"


def no_temporaries(folder: Path) -> list[str]:
    return [str(p) for p in folder.rglob("*") if ".tmp" in p.name]


class DaskCluster:
    """A `dask scheduler` and two single-thread `dask worker`s on 127.0.0.1,
    without nannies, so that a killed worker stays dead."""

    def __init__(self, folder: Path):
        self.file = folder / "scheduler.json"
        self.log = open(folder / "dask.log", "w")
        dask = str(Path(sys.executable).with_name("dask"))
        self.scheduler = subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--dashboard-address", ":0", "--scheduler-file", str(self.file)],
            stdout=self.log, stderr=subprocess.STDOUT)
        self._wait_for(lambda: self.file.exists() and self.file.stat().st_size > 0)
        self.address = json.loads(self.file.read_text())["address"]
        self.workers = [subprocess.Popen(
            [dask, "worker", self.address, "--nthreads", "1", "--no-nanny",
             "--name", f"w{n}", "--dashboard-address", ":0"],
            stdout=self.log, stderr=subprocess.STDOUT) for n in (1, 2)]
        self._wait_for(lambda: self._worker_count() == 2)

    def _worker_count(self) -> int:
        from distributed import Client

        with Client(self.address, timeout="5s") as client:
            return len(client.scheduler_info()["workers"])

    @staticmethod
    def _wait_for(condition, seconds: float = 60):
        deadline = time.monotonic() + seconds
        while not condition():
            assert time.monotonic() < deadline, "the Dask cluster did not start"
            time.sleep(0.2)

    def close(self):
        for process in self.workers + [self.scheduler]:
            if process.poll() is None:
                process.terminate()
        for process in self.workers + [self.scheduler]:
            try:
                process.wait(10)
            except subprocess.TimeoutExpired:
                process.kill()
        self.log.close()


@pytest.fixture
def cluster(tmp_path):
    c = DaskCluster(tmp_path)
    yield c
    c.close()


def test_a_shot_on_two_dask_workers_equals_one_process_bit_for_bit(
        tmp_path, cluster, reference):
    plan = write_plan(tmp_path)
    result = run(GKSHOT + [plan, "--dask", cluster.address, "--report",
                           tmp_path / "report.json"])
    assert result.returncode == 0, result.stderr
    check_against_reference(tmp_path, reference)
    report = json.loads((tmp_path / "report.json").read_text())
    # The halves of a frame are separate tasks; both workers took some.
    assert sum(t["key"].startswith("half") for t in report["tasks"]) == 12
    assert len({t["pid"] for t in report["tasks"]}) == 2
    assert no_temporaries(tmp_path) == []

    # A re-run does nothing.
    again = run(GKSHOT + [plan, "--dask", cluster.address])
    assert again.returncode == 0 and "all 24 tasks are current" in again.stderr

    # One render deleted: exactly its join and the denoises that read it run
    # again (its halves are still current).
    (tmp_path / "render" / "shot.0003.exr").unlink()
    tasks = build_graph(load_plan(plan))
    assert tasks_to_run(tasks) == ["render 0003", "denoise 0002", "denoise 0003",
                                   "denoise 0004"]
    redo = run(GKSHOT + [plan, "--dask", cluster.address, "--report",
                         tmp_path / "redo.json"])
    assert redo.returncode == 0, redo.stderr
    redone = [t["key"] for t in json.loads((tmp_path / "redo.json").read_text())["tasks"]]
    assert sorted(redone) == ["denoise 0002", "denoise 0003", "denoise 0004",
                              "render 0003"]
    check_against_reference(tmp_path, reference)


def gkrender_children(pids: set[int]) -> list[psutil.Process]:
    return [p for p in psutil.process_iter(["name", "ppid"])
            if p.info["name"] == "gkrender" and p.info["ppid"] in pids]


def test_a_killed_worker_s_render_is_retried_on_the_other(tmp_path, cluster, reference):
    plan = write_plan(tmp_path)
    shot = subprocess.Popen(GKSHOT + [str(plan), "--dask", cluster.address],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    workers = {w.pid: w for w in cluster.workers}
    deadline = time.monotonic() + 60
    while not (busy := gkrender_children(set(workers))):
        assert time.monotonic() < deadline and shot.poll() is None, "no render started"
        time.sleep(0.02)
    victim = workers[busy[0].info["ppid"]]
    render = busy[0]
    victim.send_signal(signal.SIGKILL)
    victim.wait(10)
    # The render dies with its worker (PR_SET_PDEATHSIG) instead of
    # finishing beside the retry.
    render.wait(10)
    _, stderr = shot.communicate(timeout=300)
    assert shot.returncode == 0, stderr
    check_against_reference(tmp_path, reference)
    assert no_temporaries(tmp_path) == []
    assert not psutil.pid_exists(render.pid) or render.status() == psutil.STATUS_ZOMBIE
    tasks = build_graph(load_plan(plan))
    assert all(is_current(t) for t in tasks.values())


def test_the_openjd_template_checks_and_runs_to_the_same_frames(tmp_path, reference):
    plan = write_plan(tmp_path)
    job = tmp_path / "job.yaml"
    assert run(GKSHOT + [plan, "--openjd", job]).returncode == 0
    openjd = Path(sys.executable).with_name("openjd")
    checked = run([openjd, "check", job])
    assert checked.returncode == 0, checked.stdout + checked.stderr
    for folder in ("render", "dn"):
        (tmp_path / folder).mkdir()
    ran = run([openjd, "run", job, "--step", "Denoise", "--run-dependencies"])
    assert ran.returncode == 0, ran.stdout[-3000:]
    check_against_reference(tmp_path, reference)
    # Chunks of frames: OpenJD's TASK_CHUNKING extension.
    chunked = write_plan(tmp_path, chunk=4)
    assert run(GKSHOT + [chunked, "--openjd", tmp_path / "chunked.yaml"]).returncode == 0
    assert run([openjd, "check", tmp_path / "chunked.yaml"]).returncode == 0


def test_chunks_of_frames_run_as_one_task_each(tmp_path, reference):
    plan = write_plan(tmp_path, chunk=4, render={"output": "render/shot.####.exr"},
                      task_memory_gb=0.5)
    tasks = build_graph(load_plan(plan))
    assert list(tasks) == ["render 0001-0004", "render 0005-0006", "denoise 0001-0004",
                           "denoise 0005-0006"]
    # Frame 4's denoise reads frame 5, so the first chunk waits for both.
    assert tasks["denoise 0001-0004"].deps == ["render 0001-0004", "render 0005-0006"]
    result = run(GKSHOT + [plan, "--local", "2"])
    assert result.returncode == 0, result.stderr
    check_against_reference(tmp_path, reference)


def test_another_renderer_s_shot_gets_guide_tasks_equal_to_one_process(tmp_path):
    """`beauty`: frames of another renderer (here gkrender's colour and light
    layers alone, cameras in the header), guides rendered per frame with
    --camera-from, then denoised. Frame-by-frame guides must key the
    neighbouring frames' cameras, or their motion layers differ."""
    full = [BIN / "gkrender", "--scene", "cloud-anim", "--frames", "1-3", "--res",
            "24x16", "--spp", "4", "--no-guides", "-q", "-o", tmp_path / "full.####.exr"]
    assert run(full).returncode == 0
    layers = "R,G,B,A,direct.R,direct.G,direct.B,indirect.R,indirect.G,indirect.B"
    strip = [BIN / "gkdenoise", tmp_path / "full.####.exr", "--ch", layers, "-o",
             tmp_path / "beauty.####.exr", "--frames", "1-3", "-q"]
    assert run(strip).returncode == 0
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({
        "scene": "cloud-anim", "frames": "1-3", "beauty": "beauty.####.exr",
        "guides": {"output": "guides/g.####.exr", "camera_from_beauty": True},
        "denoise": {"output": "dn/dn.####.exr"}}))
    assert list(build_graph(load_plan(plan))) == [
        "guides 0001", "guides 0002", "guides 0003", "denoise 0001", "denoise 0002",
        "denoise 0003"]
    result = run(GKSHOT + [plan, "--local", "2"])
    assert result.returncode == 0, result.stderr
    guides = [BIN / "gkrender", "--scene", "cloud-anim", "--guides-only", "-q",
              "--camera-from", tmp_path / "beauty.####.exr", "--frames", "1-3", "-o",
              tmp_path / "ref_guides.####.exr"]
    assert run(guides).returncode == 0
    denoise = [BIN / "gkdenoise", "--frames", "1-3", tmp_path / "beauty.####.exr",
               tmp_path / "ref_guides.####.exr", "--chappend", "--denoise", "-o",
               tmp_path / "ref_dn.####.exr", "-q"]
    assert run(denoise).returncode == 0
    for f in (1, 2, 3):
        assert same_pixels(tmp_path / f"ref_guides.{f:04d}.exr",
                           tmp_path / "guides" / f"g.{f:04d}.exr"), f"guides {f}"
        assert same_pixels(tmp_path / f"ref_dn.{f:04d}.exr",
                           tmp_path / "dn" / f"dn.{f:04d}.exr"), f"denoise {f}"


@pytest.mark.parametrize("change, message", [
    ({"scene": "no_such_scene.json"}, "scene: .*no_such_scene.json' does not exist"),
    ({"denoise": {"output": "render/shot.####.exr"}},
     "denoise.output: .* names the same files as render.output"),
    ({"denoise": {"output": "dn/x.####.exr", "modifiers": {"frames": 3}}},
     "denoise.modifiers.frames: a window of 7 frames is larger than the shot's 6"),
    ({"render": {"output": "render/shot.exr"}}, "render.output: .* no frame wildcard"),
    ({"rendr": {}}, "rendr: unknown key \\(did you mean 'render'\\?\\)"),
    ({"render": {"output": "r/s.####.exr", "options": ["--frames", "2"]}},
     "render.options: '--frames' is set by the plan itself"),
])
def test_bad_plans_are_refused_naming_the_key(tmp_path, change, message):
    import re

    plan = write_plan(tmp_path, **change)
    result = run(GKSHOT + [plan, "--local", "1"])
    assert result.returncode == 1
    assert re.search(message, result.stderr), result.stderr
    assert not (tmp_path / "render").exists() and not (tmp_path / "dn").exists()


def test_a_memory_request_no_worker_meets_is_refused_before_any_task(tmp_path):
    result = run(GKSHOT + [write_plan(tmp_path, task_memory_gb=1e6), "--local", "1"])
    assert result.returncode == 1
    assert "task_memory_gb: no worker offers 1e+06 GB" in result.stderr
    assert not list((tmp_path / "render").glob("*"))


def test_threads_no_worker_has_cores_for_are_refused_before_any_task(tmp_path):
    result = run(GKSHOT + [write_plan(tmp_path, task_threads=4), "--local", "1"])
    assert result.returncode == 1
    assert "task_threads: no worker offers 4 of 'cores'" in result.stderr
    assert not list((tmp_path / "render").glob("*"))


def test_an_unreachable_scheduler_is_refused_before_any_task(tmp_path):
    plan = write_plan(tmp_path)
    result = run(GKSHOT + [plan, "--dask", "tcp://127.0.0.1:9", "--connect-timeout",
                           "2"])
    assert result.returncode == 1
    assert "--dask tcp://127.0.0.1:9: cannot reach the Dask scheduler" in result.stderr
    assert not list((tmp_path / "render").glob("*.exr"))


def test_a_frame_on_disk_outside_the_shot_is_refused(tmp_path, reference):
    (tmp_path / "render").mkdir()
    (tmp_path / "render" / "shot.0007.exr").write_bytes(
        (reference / "shot.0006.exr").read_bytes())
    result = run(GKSHOT + [write_plan(tmp_path), "--local", "1"])
    assert result.returncode == 1
    assert "shot.0007.exr' (frame 7) is on disk outside the shot" in result.stderr


def test_a_truncated_or_foreign_output_is_not_current(tmp_path, reference):
    exr = tmp_path / "frame.exr"
    exr.write_bytes((reference / "shot.0001.exr").read_bytes())
    attrib = run([BIN / "gkdenoise", exr, "--attrib", "gkshot:task", "abc", "-o", exr])
    assert attrib.returncode == 0, attrib.stderr
    assert output_fingerprint(str(exr)) == "abc"
    whole = exr.read_bytes()
    exr.write_bytes(whole[:-10])
    assert output_fingerprint(str(exr)) is None
    exr.write_bytes(whole[:2000])
    assert output_fingerprint(str(exr)) is None
    assert output_fingerprint(str(reference / "shot.0001.exr")) is None  # no attribute
    # A render stopped by Ctrl-C carries the fingerprint but not all its samples.
    stopped = run(["oiiotool", reference / "shot.0001.exr", "--attrib", "gkshot:task", "abc",
                   "--attrib:type=int", "gkrender:spp_requested", "8", "-o", exr])
    assert stopped.returncode == 0, stopped.stderr
    assert output_fingerprint(str(exr)) is None
