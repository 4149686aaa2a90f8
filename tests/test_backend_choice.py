"""--impl: which MJX backend runs, and one-line errors when the asked-for one cannot."""
import pytest

from pushjax import mjx_env
from pushjax.config import ConfigError


def test_warp_without_warp_lang_says_what_to_install(monkeypatch):
    monkeypatch.setattr(mjx_env, "warp_available", lambda: False)
    with pytest.raises(ConfigError, match=r"pip install 'pushjax\[warp\]'.*--impl jax"):
        mjx_env.resolve_impl("warp")
    assert mjx_env.resolve_impl("auto") == "jax"


def _machine(monkeypatch, *, warp_installed=True, backend="gpu", warp_sees_gpu=True):
    monkeypatch.setattr(mjx_env, "warp_available", lambda: warp_installed)
    monkeypatch.setattr(mjx_env.jax, "default_backend", lambda: backend)
    monkeypatch.setattr(mjx_env, "_warp_sees_the_gpu", lambda: warp_sees_gpu)


def test_warp_on_a_gpu_it_cannot_see_names_the_other_backend(monkeypatch):
    _machine(monkeypatch, warp_sees_gpu=False)
    with pytest.raises(ConfigError, match="Warp finds no CUDA device.*--impl jax"):
        mjx_env.resolve_impl("warp")
    assert mjx_env.resolve_impl("auto") == "jax"


def test_auto_prefers_warp_where_it_runs(monkeypatch):
    _machine(monkeypatch)
    assert mjx_env.resolve_impl("auto") == "warp" and mjx_env.resolve_impl("jax") == "jax"
    _machine(monkeypatch, backend="cpu", warp_sees_gpu=False)  # the CPU: Warp runs there too
    assert mjx_env.resolve_impl("auto") == "warp"


def test_unknown_backend():
    with pytest.raises(ConfigError, match="unknown physics backend 'cuda'"):
        mjx_env.resolve_impl("cuda")


def test_train_reports_a_missing_warp_in_one_line(monkeypatch, capsys, tmp_path):
    import train
    monkeypatch.setattr(mjx_env, "warp_available", lambda: False)
    rc = train.main(["--preset", "smoke", "--impl", "warp", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert rc == 2 and "needs warp-lang" in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()  # no run directory left holding only config.json


def test_warp_kernel_load_log_is_off_after_quiet_warp():
    pytest.importorskip("warp")
    wp = mjx_env.quiet_warp()
    assert not hasattr(wp, "LOG_WARNING") or wp.config.log_level >= wp.LOG_WARNING
