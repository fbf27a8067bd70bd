"""A run releases the GIL (other Python threads go on meanwhile) and Ctrl-C stops it cleanly,
between two steps, as a KeyboardInterrupt."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import threading
import time

import echelon

#: About 2 s on one core of the reference machine: 2·10⁶ steps of the paper scenario.
LONG = {"time.horizon": 20000}


def test_another_thread_runs_while_a_run_flies() -> None:
    ticks = []
    stop = threading.Event()

    def tick() -> None:
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    ticker = threading.Thread(target=tick)
    ticker.start()
    try:
        time.sleep(0.05)
        started = time.perf_counter()
        result = echelon.run(set=LONG, record_every=10000, threads=1)
        ended = time.perf_counter()
    finally:
        stop.set()
        ticker.join(timeout=10)
    assert result.status == "completed"
    during = [t for t in ticks if started <= t <= ended]
    assert ended - started > 0.3, "the run was too short to tell"
    # Held for the run, the GIL would have stopped the ticker for all of it; released, the
    # ticker ticks about every millisecond (the waiting thread takes the GIL for a moment
    # every 50 ms to look for signals).
    gaps = [b - a for a, b in zip([started] + during, during + [ended])]
    assert len(during) > 50, len(during)
    assert max(gaps) < 0.25, max(gaps)


def interruptible(code: str, wait_for: str, timeout: float = 60) -> subprocess.CompletedProcess:
    """Runs `code` in a fresh interpreter, sends it SIGINT once it printed `wait_for`, and
    returns what it did (killed if it does not end within `timeout`)."""
    p = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert p.stdout is not None
        line = p.stdout.readline()
        assert line.strip() == wait_for, (line, p.stderr.read() if p.stderr else "")
        time.sleep(0.5)
        sent = time.perf_counter()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=timeout)
        return subprocess.CompletedProcess(p.args, p.returncode, f"{time.perf_counter() - sent}\n{out}", err)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_ctrl_c_stops_a_long_run_between_two_steps() -> None:
    # 10⁸ steps: minutes of flying, unless Ctrl-C stops it.
    p = interruptible(
        """
        import time, echelon
        print("flying", flush=True)
        started = time.perf_counter()
        try:
            echelon.run(set={"time.horizon": 1000000}, record_every=1000000)
            print("completed")
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter() - started)
        # The interpreter is fine afterwards: another run works.
        print(echelon.run(set={"time.horizon": 1}).status)
        """,
        "flying",
    )
    stopped_after, *out = p.stdout.splitlines()
    assert p.returncode == 0, p.stderr
    assert out[0].startswith("interrupted"), p.stdout
    assert out[1] == "completed"
    assert float(stopped_after) < 5, "Ctrl-C took too long to stop the run"
