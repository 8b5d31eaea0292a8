"""The bench's arithmetic (the measurements themselves are timings: not asserted in tests)."""

import pytest

from mfv_jsb.bench import CAMPAIGN_WORKERS, campaign_efficiency


def test_campaign_efficiency_is_issue_11s_formula():
    command = {"wall_s": 20.0, "cpu_s": 36.0, "steps": 2_000_000,
               "phases_s": {"startup": 1.0, "flying": 16.0, "figures": 2.5, "summary": 0.3, "exit": 0.2}}
    c = campaign_efficiency(command, 8e-6, 7e-6)
    useful = 2_000_000 * 8e-6 / CAMPAIGN_WORKERS                   # 8 s of each worker's flying
    assert c["efficiency"] == pytest.approx(useful / 20.0)
    assert c["flying_efficiency"] == pytest.approx(useful / 16.0)
    assert c["efficiency_without_figures"] == pytest.approx(useful / 17.5)
    assert c["cpu_efficiency"] == pytest.approx(2_000_000 * 7e-6 / 36.0)
    assert "cpu_efficiency" not in campaign_efficiency(command, 8e-6)
