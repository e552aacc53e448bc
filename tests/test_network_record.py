"""What happened on the network is recorded: delivery ratio, message age, lambda_2 over time.

Against hand-derived answers: lambda_2 of the path P_n is 2 (1 - cos(pi / n)) and of the
complete graph K_n is n; a link cut by range half-way through has delivery ratio 1/2 and
ages that grow by one period per exchange from the cut; a constant delay d gives every
held state the age d.  Then the recording carries the record (``net_*``), ``report``
shows it and ``plot`` draws it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from mjswarm.cli.main import main
from mjswarm.errors import RecordingError
from mjswarm.io.record import load_recording
from mjswarm.network import Network, network_settings
from mjswarm.network.log import age_quantiles, delivering_lambda2, delivery_ratio

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "tests" / "data" / "tiny.yaml"
DT = 0.01


def _path_edges(n: int) -> list[list[int]]:
    return [e for i in range(n - 1) for e in ([i, i + 1], [i + 1, i])]


def _run(settings: dict, n: int, ticks: int = 100, positions=None) -> Network:
    net = Network(network_settings(settings), n, dim=2, seed=0)
    for k in range(ticks):
        pos = None if positions is None else positions(k)
        net.exchange(k * DT, np.zeros((n, 2)), pos)
    return net


@pytest.mark.parametrize("n", [2, 5, 8])
def test_lambda2_of_a_delivering_path_and_complete_graph(n: int) -> None:
    path = _run({"graph": {"type": "edges", "edges": _path_edges(n)}}, n).record()
    assert path.time.tolist() == pytest.approx([0.25, 0.5, 0.75])  # every window, from t_0
    np.testing.assert_allclose(path.lambda2, 2.0 * (1.0 - math.cos(math.pi / n)), rtol=1e-12)
    full = _run({"graph": {"type": "complete"}}, n).record()
    np.testing.assert_allclose(full.lambda2, float(n), rtol=1e-12)
    assert full.delivering[:, ~np.eye(n, dtype=bool)].all()


def test_lambda2_counts_the_drones_in_the_swarm() -> None:
    """P_5 loses its end drone at 0.4 s (P_4 from then on), or its middle one (cut in two)."""
    edges = {"type": "edges", "edges": _path_edges(5)}
    end = _run({"graph": edges, "events": [{"time": 0.4, "drone": 4, "kind": "fail"}]}, 5)
    rec = end.record()
    assert rec.active[:, 4].tolist() == [True, False, False]
    np.testing.assert_allclose(rec.lambda2[0], 2 * (1 - math.cos(math.pi / 5)), rtol=1e-12)
    np.testing.assert_allclose(rec.lambda2[1:], 2 * (1 - math.cos(math.pi / 4)), rtol=1e-12)
    mid = _run({"graph": edges, "events": [{"time": 0.4, "drone": 2, "kind": "fail"}]}, 5)
    assert mid.record().lambda2[1:] == pytest.approx([0.0, 0.0], abs=1e-12)
    # the function itself on hand-made samples: a one-way edge weighs 1/2 once symmetrised
    one_way = np.array([[[0, 0], [1, 0]]], dtype=bool)
    assert delivering_lambda2(one_way, np.ones((1, 2), dtype=bool)) == pytest.approx([1.0])
    assert delivering_lambda2(one_way, np.array([[True, False]])) == pytest.approx([0.0])


def test_a_link_cut_half_way_by_range() -> None:
    """Two drones 3 m apart for 50 exchanges, then 8 m (disk of 5 m): ratio 1/2 each way;
    the age is 0 while in range, then t - 0.49 s (the last message's stamp)."""

    def positions(k: int) -> np.ndarray:
        return np.array([[0.0, 0.0, 1.0], [3.0 if k < 50 else 8.0, 0.0, 1.0]])

    net = _run({"graph": {"type": "complete"}, "range": {"type": "disk", "radius": 5.0}},
               2, positions=positions)  # fmt: skip
    rec = net.record()
    off = ~np.eye(2, dtype=bool)
    assert rec.attempts[off].tolist() == [100, 100]
    assert rec.delivered[off].tolist() == [50, 50]
    overall, per_link = delivery_ratio(rec.attempts, rec.delivered)
    assert overall == 0.5 and per_link[off].tolist() == [0.5, 0.5]
    assert np.isnan(per_link[0, 0])  # nothing sent to oneself
    # windows (0, .25], (.25, .5] delivered (the last delivery at 0.49 s); (.5, .75] nothing
    assert rec.lambda2 == pytest.approx([2.0, 2.0, 0.0], abs=1e-12)
    # ages: 0 at k < 50, (k - 49) dt after: mean 0.01 * (1 + ... + 50) / 100, max at k = 99
    np.testing.assert_allclose(rec.age_mean[off], 0.01 * 1275 / 100, rtol=1e-9)
    np.testing.assert_allclose(rec.age_max[off], 0.5, rtol=1e-9)
    np.testing.assert_allclose(rec.age[:, 0, 1], [0.0, 0.01, 0.26], atol=1e-12)
    assert np.isnan(rec.age[:, 0, 0]).all()  # not a link


def test_a_constant_delay_gives_every_held_state_its_age() -> None:
    net = _run({"delay": {"type": "constant", "delay": 0.05}}, 4)  # the paper's chain
    rec = net.record()
    links = net.graph(0.0) > 0
    np.testing.assert_allclose(rec.age_mean[links], 0.05, rtol=1e-9)
    np.testing.assert_allclose(rec.age_max[links], 0.05, rtol=1e-9)
    assert np.isnan(rec.age_mean[~links]).all()
    assert age_quantiles(rec.age) == pytest.approx((0.05, 0.05), rel=1e-9)
    assert delivery_ratio(rec.attempts, rec.delivered)[0] == 1.0
    # before the first arrival nothing is held: +inf on the links, left out of the quantiles
    early = _run({"delay": {"type": "constant", "delay": 0.3}}, 4, ticks=26).record()
    assert np.isinf(early.age[0][links]).all()
    assert all(math.isnan(q) for q in age_quantiles(early.age))


@pytest.fixture(scope="module")
def delayed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("net") / "delayed.npz"
    args = ["sim", str(TINY), "--duration", "1", "--delay", "50", "--out", str(path), "-q"]
    assert main(args) == 0
    return path


def test_the_recording_holds_the_record(delayed: Path) -> None:
    rec = load_recording(delayed)
    assert rec.meta["network_window"] == 0.25
    assert rec["net_time"].tolist() == pytest.approx([0.25, 0.5, 0.75])
    # tiny.yaml's three drones on the paper's chain: 1 <- 0, 2 <- 0 one way, 1 <-> 2;
    # symmetrised Laplacian [[1, -1/2, -1/2], [-1/2, 3/2, -1], [-1/2, -1, 3/2]]: 0, 3/2, 5/2
    np.testing.assert_allclose(rec["net_lambda2"], 1.5, rtol=1e-12)
    assert rec["net_attempts"].dtype == np.int64
    assert (rec["net_attempts"] == rec["net_delivered"]).all()  # no loss
    links = rec["net_attempts"] > 0
    np.testing.assert_allclose(rec["net_age"][:, links], 0.05, rtol=1e-9)


def test_report_and_plot_show_the_network(
    delayed: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["report", str(delayed)]) == 0
    text = capsys.readouterr().out
    assert "network (window 0.25 s)" in text
    assert "delivery ratio                   1.000" in text
    assert "message age median / 95th        0.050 / 0.050 s" in text
    assert "lambda_2 min / median            1.5 / 1.5" in text
    assert main(["report", str(delayed), "--json"]) == 0
    net = json.loads(capsys.readouterr().out)["network"]
    assert net["delivery_ratio"] == 1.0 and net["samples"] == 3
    assert net["lambda2"]["min"] == pytest.approx(1.5)
    assert main(["plot", str(delayed), "-o", str(tmp_path), "--size", "800x600"]) == 0
    written = capsys.readouterr().out.split()
    for name in ("network_graph.png", "network.png"):
        assert str(tmp_path / name) in written
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_ideal_run_has_no_record(tmp_path: Path) -> None:
    path = tmp_path / "ideal.npz"
    assert main(["sim", str(TINY), "--duration", "0.1", "--out", str(path), "-q"]) == 0
    rec = load_recording(path)
    assert not [k for k in rec.arrays if k.startswith("net_")]
    assert "network_window" not in rec.meta


def test_a_record_of_the_wrong_length_is_refused(delayed: Path, tmp_path: Path) -> None:
    with np.load(delayed, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["net_lambda2"] = arrays["net_lambda2"][:-1]
    bad = tmp_path / "bad.npz"
    np.savez(bad, **arrays)
    with pytest.raises(RecordingError, match="'net_lambda2' has 2 samples, net_time has 3"):
        load_recording(bad)
