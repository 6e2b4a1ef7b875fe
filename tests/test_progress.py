"""The progress line of a run that starts late (a resumed run)."""

import re

from debrismps.progress import ProgressDisplay


def test_rate_and_eta_count_from_the_first_update(monkeypatch):
    clock = {"now": 100.0}
    monkeypatch.setattr("debrismps.progress.time.perf_counter", lambda: clock["now"])
    progress = ProgressDisplay(stop_time=2.0, enabled=False)
    progress.update(1.5, 30000, dict)  # resumed at t = 1.5 s, step 30000
    clock["now"] += 10.0  # 10 s wall for 0.1 s simulated and 2000 steps
    line = progress.line(1.6, 32000, {"fluid": 5})
    rate = float(re.search(r"([\d.]+) steps/s", line).group(1))
    eta = float(re.search(r"ETA\s+([\d.]+) s", line).group(1))
    assert rate == 200.0  # 2000 steps in 10 s, not 32000
    assert eta == 40.0  # 0.4 s left at 0.1 s per 10 s
    assert "fluid=5" in line
