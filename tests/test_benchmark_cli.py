"""scripts/benchmark.py's key=value arguments reach the suite's run()."""

import importlib
import json

from driving.commands import benchmark


def test_values_parse_as_ints_int_lists_or_text():
    assert benchmark._value("64") == 64
    assert benchmark._value("64,256") == (64, 256)
    assert benchmark._value("large_loop") == "large_loop"
    assert benchmark._value("a,1") == "a,1"


def test_agent_options_reach_its_run_and_others_get_no_out(tmp_path, monkeypatch):
    calls = {}
    for suite in ("agent", "env"):
        mod = importlib.import_module(benchmark.SUITES[suite])

        def fake(*args, _suite=suite, **kwargs):
            calls[_suite] = (args, kwargs)
            return {"ok": _suite}
        monkeypatch.setattr(mod, "run", fake)
    out = tmp_path / "agent.json"
    benchmark.main(["agent", "num_threads=1", "pixel_batches=64", "vector_batches=64,256", f"out={out}"])
    assert calls["agent"] == ((out,), {"num_threads": 1, "pixel_batches": 64,
                                       "vector_batches": (64, 256)})
    assert json.loads(out.read_text()) == {"ok": "agent"}
    benchmark.main(["env", "steps=10", f"out={tmp_path / 'env.json'}"])
    assert calls["env"] == ((), {"steps": 10})


def test_every_suite_is_reachable_and_sim2real_takes_its_steps(tmp_path, monkeypatch):
    for suite, name in benchmark.SUITES.items():
        assert callable(importlib.import_module(name).run), suite
    mod = importlib.import_module(benchmark.SUITES["sim2real"])
    monkeypatch.setattr(mod, "run", lambda **kw: {"sim2real": kw})
    benchmark.main(["sim2real", "steps=5", f"out={tmp_path / 's.json'}"])
    assert json.loads((tmp_path / "s.json").read_text()) == {"sim2real": {"steps": 5}}
