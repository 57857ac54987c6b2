"""Saving a trajectory: ``trajectory.npz`` (all states), ``trajectory.csv`` and a plot.

npz arrays: ``t`` [s], ``states`` (n_t, n_states) in SI units, ``state_names``,
``delta``, ``delta_dot``, ``current``, ``voltage``, ``friction_torque``,
``friction_power``, and ``summary`` (the JSON summary as a string).
csv columns: t_s, delta_deg, delta_dot_deg_s, current_a, voltage_v,
friction_torque_nm, friction_power_w. The png needs the ``plots`` extra (matplotlib).
Every file is written atomically.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from flutter_env.io import atomic_path
from flutter_env.model.assembly import FinActuatorSystem
from flutter_env.sim.reference import Trajectory
from flutter_env.strict_json import dumps


def save_trajectory(out: Path, system: FinActuatorSystem, tr: Trajectory, summary: dict) -> dict:
    """Write the three files into ``out``; return their paths."""
    out.mkdir(parents=True, exist_ok=True)
    files = {"npz": str(out / "trajectory.npz"), "csv": str(out / "trajectory.csv"),
             "png": str(out / "trajectory.png")}
    with atomic_path(files["npz"]) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, t=tr.t, states=tr.states, state_names=np.array(system.layout.names),
                                delta=tr.delta, delta_dot=tr.delta_dot, current=tr.current,
                                voltage=tr.voltage, friction_torque=tr.friction_torque,
                                friction_power=tr.friction_power, summary=dumps(summary))
    cols = np.column_stack([tr.t, np.degrees(tr.delta), np.degrees(tr.delta_dot), tr.current, tr.voltage,
                            tr.friction_torque, tr.friction_power])
    with atomic_path(files["csv"]) as tmp:
        np.savetxt(tmp, cols, delimiter=",", fmt="%.9g", comments="",
                   header="t_s,delta_deg,delta_dot_deg_s,current_a,voltage_v,friction_torque_nm,"
                          "friction_power_w")
    try:
        import matplotlib  # noqa: F401
    except ImportError:  # plots are an optional extra: pip install "flutter_env[plots]"
        del files["png"]
        return files
    with atomic_path(files["png"]) as tmp:
        plot_trajectory(tmp, system, tr, summary)
    return files


def plot_trajectory(path: Path, system: FinActuatorSystem, tr: Trajectory, summary: dict) -> None:
    """Fin angle, motor voltage/current and friction power versus time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    ax[0].plot(tr.t, np.degrees(tr.delta), lw=0.8)
    e = math.degrees(system.e)
    if e > 0:
        for s in (-e, e):
            ax[0].axhline(s, color="gray", lw=0.6, ls="--")
    ax[0].set_ylabel("fin angle δ [deg]")
    ax[0].set_title(f"V = {summary['speed_m_s']:g} m/s, e = {e:g}°, friction {summary['friction']}: "
                    f"{summary['classification']}, A = {_fmt(summary['amplitude_deg'])}°, "
                    f"f = {_fmt(summary['frequency_hz'])} Hz", fontsize=9)
    ax[1].plot(tr.t, tr.voltage, lw=0.7, label="voltage [V]")
    ax[1].plot(tr.t, tr.current, lw=0.7, label="current [A]")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[1].set_ylabel("motor")
    ax[2].plot(tr.t, tr.friction_power, lw=0.7)
    ax[2].set_ylabel("friction power [W]")
    ax[2].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=110)
    plt.close(fig)


def _fmt(value: float | None) -> str:
    """3 significant digits, or "-" where the value is undefined."""
    return "-" if value is None or not math.isfinite(value) else f"{value:.3g}"
