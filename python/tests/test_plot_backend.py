"""finger_lq.plot picks a backend only where the current one cannot draw: without a display it switches an
interactive backend to Agg, but keeps a module:// backend such as Jupyter's inline one (which needs no display;
switching it hid every figure drawn without an `ax` in a notebook)."""
import pytest

matplotlib = pytest.importorskip("matplotlib")

from finger_lq import plot  # noqa: E402


@pytest.mark.parametrize("backend, switched", [("module://matplotlib_inline.backend_inline", False),
                                               ("agg", False), ("TkAgg", True)])
def test_backend_without_a_display(monkeypatch, backend, switched):
    used = []
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setattr(matplotlib, "get_backend", lambda: backend)
    monkeypatch.setattr(matplotlib, "use", lambda name, *a, **k: used.append(name))
    plot._pyplot()
    assert used == (["Agg"] if switched else [])
