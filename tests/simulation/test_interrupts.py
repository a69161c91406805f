"""Ctrl-C at random moments: the run stops promptly with KeyboardInterrupt, resources closed, samples kept."""

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

TARGET = Path(__file__).with_name("interrupt_target.py")


def interrupt_once(path, delay_s, tmp_path):
    log = tmp_path / f"resource_{path}_{delay_s:.3f}.log"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[2]), os.environ.get("PYTHONPATH", "")]))
    child = subprocess.Popen([sys.executable, str(TARGET), path, str(log)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env=env)
    assert child.stdout.readline().strip() == "started"
    time.sleep(delay_s)
    sent = time.perf_counter()
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=60)
    stopped_after = time.perf_counter() - sent
    report = json.loads(out.strip().splitlines()[-1])
    return report, stopped_after, log.read_text() if log.exists() else "", err


@pytest.mark.timeout(300)
@pytest.mark.parametrize("path, tries, latest_s", [("compiled", 8, 1.2), ("interpreted", 6, 1.2), ("rk4", 6, 0.2)])
def test_sigint_at_random_moments_stops_cleanly(path, tries, latest_s, tmp_path):
    # the whole-run path is one compiled call of a few tenths of a second: the signal lands inside it
    rng = random.Random(20261218 + len(path))
    for k in range(tries):
        delay = rng.uniform(0.02, latest_s)
        report, stopped_after, log, err = interrupt_once(path, delay, tmp_path)
        where = f"{path}, try {k}, SIGINT after {delay:.3f} s: {report} {err[-300:]}"
        assert report["raised"] == "KeyboardInterrupt", where
        assert report["after_start_s"] - delay < 2.0, where  # raised within 2 s of the signal
        assert stopped_after < 30.0, where  # and the process ended
        assert report["samples"] > 0, where
        assert "Traceback" not in err and "Inf detected" not in err, where
        if path != "rk4":
            assert log.splitlines() == ["open", "close handle"], where  # opened once, closed exactly once
