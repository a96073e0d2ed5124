"""PNG figures of the reproduction, one per figure of the paper (Figs. 8-14)."""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use('Agg')  # files only; no display on CI or robots

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from shark_sim import metrics
from shark_sim.batch import Trajectories

FIGURES = (
    'fig08_surge_speed.png',
    'fig09_speed_vs_frequency.png',
    'fig10_turning_radius.png',
    'fig11_yaw_rate.png',
    'fig12_diving_velocity.png',
    'fig13_spiral_path.png',
    'fig14_spiral_states.png',
    'attitude_6dof.png',
)


# Each figure's margins (fractions of the figure), set rather than found: tight_layout's search for them
# was a third of the drawing time. These hold the widest tick labels the figures have had, with room over.
_ONE_AXES = {'left': 0.13, 'right': 0.98, 'bottom': 0.15, 'top': 0.91}  # 7 x 4 in
_WIDE_AXES = {'left': 0.08, 'right': 0.98, 'bottom': 0.15, 'top': 0.91}  # 8 x 4 in
_PATH_3D = {'left': 0.03, 'right': 0.97, 'bottom': 0.05, 'top': 0.93}
_THREE_ROWS = {'left': 0.12, 'right': 0.98, 'bottom': 0.085, 'top': 0.95, 'hspace': 0.14}
_THREE_COLUMNS = {'left': 0.055, 'right': 0.99, 'bottom': 0.15, 'top': 0.91, 'wspace': 0.23}


def _save(fig: Figure, path: Path, margins: dict[str, float] = _ONE_AXES) -> None:
    fig.subplots_adjust(**margins)
    # zlib's fastest level: the same pixels in files 9 % larger, and shark-reproduce 5 % less CPU (PIL's default
    # level 6 spent a tenth of the drawing time compressing).
    fig.savefig(path, dpi=110, pil_kwargs={'compress_level': 1})
    plt.close(fig)


def _series(rows: list[dict[str, Any]], key: str, x: str, y: str) -> dict[float, tuple[list[float], list[float]]]:
    grouped: dict[float, tuple[list[float], list[float]]] = defaultdict(lambda: ([], []))
    for row in sorted(rows, key=lambda r: r[x]):
        grouped[row[key]][0].append(row[x])
        grouped[row[key]][1].append(row[y])
    return dict(sorted(grouped.items()))


def write_all(out_dir: Path, traj: Trajectories, result: dict[str, Any]) -> list[Path]:
    """Write every figure into ``out_dir``; returns their paths (no 6-DOF one where no case ran in 6-DOF)."""
    t = traj.t
    paths = [out_dir / name for name in FIGURES]

    fig, ax = plt.subplots(figsize=(7, 4))
    for i, case in enumerate(traj.cases):
        if case.name.startswith('surge/'):
            u = traj.x[i, :, 6]
            line, = ax.plot(t, u, lw=0.6, alpha=0.5)
            ax.plot(t, metrics.centered_period_average(t, u, case.frequency), color=line.get_color(),
                    label=f'{case.frequency:g} Hz')
    ax.set(xlabel='time (s)', ylabel='surge speed u (m/s)', title='Surge speed from rest, offset 0 (Fig. 8)')
    # Placed, not 'best': the search over 3000-point lines cost 0.1 s a figure.
    ax.legend(title='frequency', loc='lower right')
    ax.grid(alpha=0.3)
    _save(fig, paths[0])

    fig, ax = plt.subplots(figsize=(7, 4))
    for offset, (f, v) in _series(result['speed'], 'offset_deg', 'frequency_hz', 'mean_speed_m_s').items():
        ax.plot(f, v, 'o-', label=f'{offset:g} deg')
    ax.set(xlabel='frequency (Hz)', ylabel='mean speed (m/s)', title='Cruise speed vs frequency (Fig. 9)')
    ax.legend(title='offset')
    ax.grid(alpha=0.3)
    _save(fig, paths[1])

    for path, key, label, title in (
        (paths[2], 'radius_body_lengths', 'turning radius (body lengths)', 'Turning radius vs offset (Fig. 10)'),
        (paths[3], 'yaw_rate_deg_s', 'yaw rate (deg/s)', 'Yaw rate vs offset (Fig. 11)'),
    ):
        fig, ax = plt.subplots(figsize=(7, 4))
        for freq, (o, y) in _series(result['turning'], 'frequency_hz', 'offset_deg', key).items():
            ax.plot(o, y, 'o-', label=f'{freq:g} Hz')
        ax.set(xlabel='offset (deg)', ylabel=label, title=title)
        ax.legend(title='frequency')
        ax.grid(alpha=0.3)
        _save(fig, path)

    fig, ax = plt.subplots(figsize=(7, 4))
    for freq, (a, w) in _series(result['diving'], 'frequency_hz', 'fin_angle_deg', 'diving_velocity_m_s').items():
        ax.plot(a, w, 'o-', label=f'{freq:g} Hz')
    ax.axhline(0.0, color='k', lw=0.5)
    ax.set(xlabel='pectoral fin angle (deg)', ylabel='diving velocity (m/s, + down)',
           title='Diving velocity vs fin angle, roll and pitch frozen (Fig. 12)')
    ax.legend(title='frequency')
    ax.grid(alpha=0.3)
    _save(fig, paths[4])

    spiral = next(i for i, c in enumerate(traj.cases) if c.name.startswith('spiral/'))
    x = traj.x[spiral]
    fig = plt.figure(figsize=(6, 5))
    ax3 = fig.add_subplot(projection='3d')
    ax3.plot(x[:, 0], x[:, 1], -x[:, 2])
    ax3.set(xlabel='north (m)', ylabel='east (m)', zlabel='height (m, -depth)', title='Spiral descent path (Fig. 13)')
    _save(fig, paths[5], _PATH_3D)

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    axes[0].plot(t, x[:, 6], label='u')
    axes[0].plot(t, x[:, 7], label='v')
    axes[0].plot(t, x[:, 8], label='w')
    axes[0].set(ylabel='velocity (m/s)')
    axes[1].plot(t, np.degrees(x[:, 11]), label='r')
    axes[1].set(ylabel='yaw rate (deg/s)')
    axes[2].plot(t, x[:, 2], label='depth z')
    axes[2].set(ylabel='depth (m)', xlabel='time (s)')
    axes[0].set_title('Spiral descent states (Fig. 14)')
    for ax, place in zip(axes, ('upper left', 'upper right', 'upper left'), strict=True):
        ax.legend(loc=place)
        ax.grid(alpha=0.3)
    _save(fig, paths[6], _THREE_ROWS)

    rows = result['six_dof']
    if not rows:  # a formulation run only with the paper's frozen degrees of freedom
        return paths[:-1]
    fig, ax = plt.subplots(figsize=(8, 4))
    index = np.arange(len(rows))
    ax.bar(index - 0.2, [r['max_abs_pitch_deg'] for r in rows], 0.4, label='max |pitch|')
    ax.bar(index + 0.2, [r['max_abs_roll_deg'] for r in rows], 0.4, label='max |roll|')
    ax.set(xlabel='case (in experiment order)', ylabel='angle (deg)',
           title='Attitude of every case rerun in 6-DOF', ylim=(0, max(10.0, math.ceil(
               max(r['max_abs_pitch_deg'] for r in rows) / 5) * 5)))
    ax.legend()
    ax.grid(alpha=0.3, axis='y')
    _save(fig, paths[7], _WIDE_AXES)
    return paths


def write_comparison(path: Path, results: dict[str, dict[str, Any]]) -> Path:
    """One figure setting the formulations side by side: speed, turning radius, diving velocity."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    styles = ('-', '--', ':')
    for style, (name, result) in zip(styles, results.items(), strict=False):
        rows = [r for r in result['speed'] if r['offset_deg'] == 0.0]
        f, v = _series(rows, 'offset_deg', 'frequency_hz', 'mean_speed_m_s')[0.0]
        axes[0].plot(f, v, 'o' + style, label=name)
        turns = _series(result['turning'], 'frequency_hz', 'offset_deg', 'radius_body_lengths')
        for freq in (min(turns), max(turns)):
            o, radius = turns[freq]
            axes[1].semilogy(o, radius, 'o' + style, label=f'{name}, {freq:g} Hz')
        dives = _series(result['diving'], 'frequency_hz', 'fin_angle_deg', 'diving_velocity_m_s')
        a, w = dives[max(dives)]
        axes[2].plot(a, w, 'o' + style, label=f'{name}, {max(dives):g} Hz')
    axes[0].set(xlabel='frequency (Hz)', ylabel='mean speed (m/s)', title='Cruise, offset 0')
    axes[1].set(xlabel='offset (deg)', ylabel='turning radius (body lengths)', title='Turning radius')
    axes[1].axhline(1.4, color='k', lw=0.6, ls='-.', label='paper: 1.4 BL (0.2 Hz, 12 deg)')
    axes[2].set(xlabel='pectoral fin angle (deg)', ylabel='diving velocity (m/s, + down)',
                title='Diving, roll and pitch frozen')
    for ax in axes:
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    _save(fig, path, _THREE_COLUMNS)
    return path
