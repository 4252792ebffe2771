"""The options of ``vbench run`` and ``vbench campaign`` on a command line.

In process, no ROS; the shared checks and how each test works: tests/cli/option_checks.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.cli.option_checks import (
    one_line_exit_2,
    run,
)

# --- run / campaign, in process: what they refuse before a process starts -------------------


@pytest.fixture
def ros_env_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    """``run`` and ``campaign`` set this process's discovery range (configure_network): put it
    back after the test, as it was."""
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def test_rerun_bind_reaches_the_viewer_run_and_campaign_start(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, ros_env_kept: None
) -> None:
    """``--rerun`` (default URL) starts a viewer listening on ``--rerun-bind``. A real one needs
    a display, so its start is replaced by one that records the bind and refuses, as a viewer
    without a display does: one line, exit 2, before any process starts."""
    from analysis import rerun_view
    from analysis.rerun_view import ViewerError

    seen: list[str] = []

    def spawn(exe: str, port: int = 0, bind: str = "", headless: bool = False) -> None:
        seen.append(bind)
        raise ViewerError("no display (test)")

    monkeypatch.setattr(rerun_view, "spawn_viewer", spawn)
    monkeypatch.setattr(rerun_view, "viewer_executable", lambda: "rerun")
    camp = tmp_path / "c.yaml"
    camp.write_text("name: c\nroad_class: C\nspeed_kmh: 10\nduration_s: 2\nsuspensions: [linear]\n")
    base = [
        "run",
        "--suspension",
        "linear",
        "--road",
        "C",
        "--speed-kmh",
        "10",
        "--duration-s",
        "2",
    ]
    for args in (
        base,
        [*base, "--rerun-bind", "0.0.0.0"],
        ["campaign", str(camp), "--rerun-bind", "::"],
    ):
        r = run(*args, "--rerun", "--out", str(tmp_path / "bags"))
        one_line_exit_2(r, "vbench: error: no display (test)")
    assert seen == ["127.0.0.1", "0.0.0.0", "::"]
    assert not (tmp_path / "bags" / "c").exists()


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--band-lo", "1", "--band-hi", "0.5"], "n_lo < n_hi"),
        (["--lead-s", "0.01"], "--lead-s must be in [0.05, 5] s, got 0.01"),
        (["--sensors", "/nonexistent/s.yaml"], "sensors file '/nonexistent/s.yaml' not found"),
        (["--actuator-config", "/nonexistent/a.yaml"], "actuator file '/nonexistent/a.yaml'"),
        (["--ramp-in-s", "0"], "ramp-in must be in (0, 20] s"),
        (["--waviness", "9"], "waviness w = 9 is outside 0.5..4"),
        (["--method", "ar1"], "invalid choice: 'ar1'"),
    ],
)
def test_bad_run_options_are_refused_before_any_process(
    tmp_path: Path, extra: list[str], needle: str, ros_env_kept: None
) -> None:
    """``vbench run`` validates everything before it starts a process (so no ROS here)."""
    r = run(
        "run",
        "--suspension",
        "linear",
        "--road",
        "C",
        "--speed-kmh",
        "10",
        "--duration-s",
        "2",
        "--out",
        str(tmp_path / "bags"),
        *extra,
    )
    one_line_exit_2(r, needle)
    assert not any((tmp_path / "bags").glob("*"))


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--lead-s", "6"], "--lead-s must be in [0.05, 5] s, got 6"),
        (["--sensors", "/nonexistent/s.yaml"], "sensors file '/nonexistent/s.yaml' not found"),
        (["--actuator-config", "/nonexistent/a.yaml"], "actuator file '/nonexistent/a.yaml'"),
    ],
)
def test_bad_campaign_options_are_refused_before_any_run(
    tmp_path: Path, extra: list[str], needle: str, ros_env_kept: None
) -> None:
    camp = tmp_path / "c.yaml"
    camp.write_text("name: c\nroad_class: C\nspeed_kmh: 10\nduration_s: 2\nsuspensions: [linear]\n")
    one_line_exit_2(run("campaign", str(camp), "--out", str(tmp_path / "bags"), *extra), needle)
    assert not (tmp_path / "bags" / "c").exists()


def test_a_file_as_out_says_out_is_a_folder(tmp_path: Path, ros_env_kept: None) -> None:
    """run and campaign: --out names the folder the bag (or the campaign) goes into."""
    f = tmp_path / "file"
    f.write_text("mine\n")
    road = ["--road", "C", "--speed-kmh", "10", "--duration-s", "2"]
    r = run("run", "--suspension", "linear", *road, "--out", str(f))
    one_line_exit_2(r, f"--out '{f}' is a file: it names the folder the bag goes into")
    camp = tmp_path / "c.yaml"
    camp.write_text("name: c\nroad_class: C\nspeed_kmh: 10\nduration_s: 2\nsuspensions: [linear]\n")
    r = run("campaign", str(camp), "--out", str(f))
    one_line_exit_2(r, "is a file: it names the folder the campaign's folder goes into")
    assert f.read_text() == "mine\n"


@pytest.mark.parametrize(
    ("value", "needle"),
    [
        ("8765", "--foxglove takes ADDR:PORT (e.g. 127.0.0.1:8765), got '8765'"),
        (":8765", "--foxglove takes ADDR:PORT (e.g. 127.0.0.1:8765), got ':8765'"),
        ("127.0.0.1:0", "--foxglove: port must be an integer in 1..65535, got 0"),
        ("127.0.0.1:65536", "--foxglove: port must be an integer in 1..65535, got 65536"),
        ("127.0.0.1:ws", "--foxglove: port must be an integer in 1..65535, got 'ws'"),
        ("no-such-host.invalid:8765", "--foxglove: cannot resolve 'no-such-host.invalid'"),
    ],
)
def test_bad_foxglove_endpoints_are_refused_before_any_process(
    tmp_path: Path, value: str, needle: str, ros_env_kept: None
) -> None:
    """``run`` and ``campaign`` refuse a bad ``--foxglove ADDR:PORT`` in one line, exit 2."""
    road = ["--road", "C", "--speed-kmh", "10", "--duration-s", "2"]
    out = ["--out", str(tmp_path / "bags"), "--foxglove", value]
    one_line_exit_2(run("run", "--suspension", "linear", *road, *out), needle)
    camp = tmp_path / "c.yaml"
    camp.write_text("name: c\nroad_class: C\nspeed_kmh: 10\nduration_s: 2\nsuspensions: [linear]\n")
    one_line_exit_2(run("campaign", str(camp), *out), needle)
    assert not (tmp_path / "bags").exists()


def test_a_taken_foxglove_port_refuses_the_run(tmp_path: Path, ros_env_kept: None) -> None:
    """A port another program listens on: one line naming it, exit 2, before any process (so
    the run never starts to fail later in its bridge)."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = run(
            "run",
            *("--suspension", "linear", "--road", "C", "--speed-kmh", "10", "--duration-s", "2"),
            *("--out", str(tmp_path / "bags"), "--foxglove", f"127.0.0.1:{port}"),
        )
    one_line_exit_2(r, f"--foxglove: cannot listen on 127.0.0.1:{port}: Address already in use")
    assert not (tmp_path / "bags").exists()


def test_foxglove_listens_on_localhost_unless_told_and_warns_beyond_it(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The default is localhost's 8765; an address the network reaches gets the warning line."""
    from vbench_cli import listen
    from vbench_cli.run import run_parser, warn_network

    road = ["--suspension", "linear", "--road", "C", "--speed-kmh", "10"]
    assert run_parser().parse_args([*road, "--foxglove"]).foxglove == "127.0.0.1:8765"
    assert run_parser().parse_args(road).foxglove is None
    assert listen.parse_endpoint("[::1]:9000", "--foxglove") == ("::1", 9000)
    for host in ("127.0.0.1", "localhost", "::1"):
        assert listen.network_warning(host, 8765, "--foxglove") is None, host
    line = listen.network_warning("0.0.0.0", 8765, "--foxglove")
    assert line == (
        "warning: --foxglove listens on 0.0.0.0:8765, not localhost only: "
        "anyone on the network can watch the run"
    )
    warn_network(run_parser().parse_args([*road, "--foxglove", "0.0.0.0:8765"]))
    warn_network(run_parser().parse_args([*road, "--foxglove"]))
    assert capsys.readouterr().err == line + "\n"
