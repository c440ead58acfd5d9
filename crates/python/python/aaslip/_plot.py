"""matplotlib drawings of gaits and utilities (matplotlib is imported only when drawing)."""

from __future__ import annotations

from typing import Any


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install matplotlib") from e
    return plt


def _axes(ax: Any) -> Any:
    plt = _pyplot()
    if ax is not None:
        return ax.figure, list(ax) if isinstance(ax, (list, tuple)) else [ax]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), constrained_layout=True)
    return fig, list(axes)


def _draw(g: Any, axes: Any, label: str) -> None:
    k = g.knots
    path = axes[0]
    path.plot(k["x"], k["y"], label=label)
    path.set_xlabel("x (relative to the foot)")
    path.set_ylabel("body height y")
    path.set_title("stance path")
    if len(axes) > 1:
        axes[1].plot(k["t"], k["leg_force"], label=label)
        axes[1].set_xlabel("time since touchdown")
        axes[1].set_ylabel("leg force")
        axes[1].set_title("leg force")
    if len(axes) > 2:
        axes[2].plot(k["t"], k["tau"], label=label)
        axes[2].set_xlabel("time since touchdown")
        axes[2].set_ylabel("ankle torque")
        axes[2].set_title("ankle torque")


def gait(g: Any, ax: Any = None) -> Any:
    """Stance path, leg force and ankle torque of one gait."""
    fig, axes = _axes(ax)
    _draw(g, axes, f"{g.model.upper()} CoT {g.cot:.4f}")
    axes[0].legend(fontsize="small")
    fig.suptitle(f"{g.model.upper()}: h = {g.apex_height:g}, v = {g.apex_velocity:g}, "
                 f"alpha = {g.alpha:g} ({g.status}, {g.family})")
    return fig


def utility(u: Any, ax: Any = None) -> Any:
    """Both models' stances over each other."""
    fig, axes = _axes(ax)
    _draw(u.aslip, axes, f"ASLIP CoT {u.aslip.cot:.4f}")
    _draw(u.aaslip, axes, f"AASLIP CoT {u.aaslip.cot:.4f}")
    axes[0].legend(fontsize="small")
    pct = u.utility_percent
    fig.suptitle(f"h = {u.aaslip.apex_height:g}, v = {u.aaslip.apex_velocity:g}, alpha = "
                 f"{u.aaslip.alpha:g}: ankle utility {'-' if pct is None else f'{pct:.3f}'} %")
    return fig
