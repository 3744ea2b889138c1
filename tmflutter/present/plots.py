"""Report-quality plots.  Each function takes an existing axes (or makes a figure) and returns it.

Drawing only: the results arrive as objects (a transfer matrix, a stability map, a sensitivity
table, …) and are read through their attributes; nothing of the science is imported here, so the
results' ``.plot()`` methods can import this module without a cycle.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from ..units import rad_s_to_rpm

# The main aerodynamic entries for whirl flutter: the loads from pitch θ, each with its partner
# from yaw ψ that an isotropic rotor makes equal (with the sign shown).
MAIN_ENTRIES = ((1, 4, "Fy/θ", 2, 5, 1.0, "Fz/ψ"), (2, 4, "Fz/θ", 1, 5, -1.0, "−Fy/ψ"),
                (4, 4, "My/θ", 5, 5, 1.0, "Mz/ψ"), (5, 4, "Mz/θ", 4, 5, -1.0, "−My/ψ"))


def plot_transfer_matrix(tm, op: int = 0, entries=None, axes=None, fit_band_hz: float | None = None):
    """Magnitude and phase of the main entries of H against frequency, normalized to propeller
    derivative units (forces by q∞S, moments by q∞SD), with the linear fit H0 + iωH1 dashed and
    the isotropic partner from yaw dotted.  Phase is left out where the entry is negligible.

    Returns the (2, n_entries) array of axes.
    """
    entries = entries or MAIN_ENTRIES
    if axes is None:
        fig, axes = plt.subplots(2, len(entries), figsize=(3.2 * len(entries), 6), sharex=True,
                                 constrained_layout=True)
    axes = np.asarray(axes).reshape(2, -1)
    Hn = tm.normalized(op)
    f = tm.frequency_hz
    d = tm.derivatives(fit_band_hz)
    q = 0.5 * tm.density_kg_m3[op] * tm.airspeed_m_s[op] ** 2
    s_ref = math.pi * tm.radius_m**2
    largest = max(np.max(np.abs(Hn[:, i, j])) for i, j, *_ in entries)
    for n, (i, j, label, pi, pj, sign, partner) in enumerate(entries):
        ax_mag, ax_ph = axes[0, n], axes[1, n]
        norm = q * s_ref * (2.0 * tm.radius_m if i >= 3 else 1.0)
        fit = (d.H0[op, i, j] + 1j * tm.omega_rad_s * d.H1[op, i, j]) / norm
        for values, style, name in ((Hn[:, i, j], dict(color="C0", lw=1.6), f"{label} identified"),
                                    (sign * Hn[:, pi, pj], dict(color="C1", lw=1.0, ls=":"), partner),
                                    (fit, dict(color="k", lw=0.9, ls="--"), "H0 + iωH1")):
            ax_mag.plot(f, np.abs(values), label=name, **style)
            phase = np.where(np.abs(values) > 1e-6 * largest, np.degrees(np.angle(values)), np.nan)
            ax_ph.plot(f, phase, **style)
        for ax in (ax_mag, ax_ph):
            ax.axvspan(0, d.band_hz, color="0.92", zorder=0)
            ax.grid(True, lw=0.4)
        ax_mag.set_title(label)
        ax_mag.legend(fontsize=7, loc="best")
        ax_ph.set_ylim(-185, 185)
        ax_ph.set_yticks(range(-180, 181, 90))
        ax_ph.set_xlabel("frequency [Hz]")
    axes[0, 0].set_ylabel("|H| / (q∞S), /(q∞SD) [1/rad]")
    axes[1, 0].set_ylabel("phase [deg]")
    axes[0, 0].figure.suptitle(
        f"{tm.label}: V = {tm.airspeed_m_s[op]:.4g} m/s, "
        f"{rad_s_to_rpm(tm.rotor_speed_rad_s[op]):.5g} rpm, fit band (shaded) 0–{d.band_hz:g} Hz", fontsize=10)
    return axes


def plot_derivatives(d, names, ax=None):
    """Propeller derivatives against airspeed (one line each); returns the axes."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for name in names:
        ax.plot(d.airspeed_m_s, d.values[name], marker="o", label=name)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("airspeed [m/s]")
    ax.set_ylabel("derivative [-]")
    ax.grid(True, lw=0.4)
    ax.legend(ncol=2, fontsize=8)
    return ax


def plot_campbell(diagram, ax=None, harmonics: int = 8):
    """Campbell diagram: blade frequencies [Hz] against rotor speed [rpm] with the per-revolution
    lines 1P…nP and the operating speed; returns the axes."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(7.5, 5.5), constrained_layout=True)
    rpm = rad_s_to_rpm(diagram.rotor_speed_rad_s)
    styles = {"oop": "-", "ip": "--", "tor": ":", "flap": "-."}
    top = 0.0
    for label, f in sorted(diagram.frequency_hz.items(), key=lambda kv: np.nanmin(kv[1])):
        kind = label.rstrip("0123456789")
        ax.plot(rpm, f, styles.get(kind, "-"), marker="o", ms=3, label=label)
        top = max(top, np.nanmax(f))
    omega_hz = diagram.rotor_speed_rad_s / (2 * math.pi)
    for n in range(1, harmonics + 1):
        ax.plot(rpm, n * omega_hz, color="0.6", lw=0.7)
        if n * omega_hz[-1] < 1.05 * top:
            ax.annotate(f"{n}P", (rpm[-1], n * omega_hz[-1]), fontsize=7, color="0.4", xytext=(2, 0),
                        textcoords="offset points", va="center")
    if diagram.operating_rotor_speed_rad_s is not None:
        ax.axvline(rad_s_to_rpm(diagram.operating_rotor_speed_rad_s), color="k", lw=0.8, ls="-.",
                   label="operating speed")
    ax.set_xlim(rpm[0], rpm[-1])
    ax.set_ylim(0, 1.08 * top)
    ax.set_xlabel("rotor speed [rpm]")
    ax.set_ylabel("blade frequency [Hz]")
    ax.set_title("Campbell diagram (in vacuum; oop solid, ip dashed, torsion dotted, flap dash-dot)", fontsize=9)
    ax.grid(True, lw=0.4)
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    return ax


def plot_stability_map(smap, ax=None, overlay=()):
    """Stability map over the support frequencies: the unstable region shaded (whirl flutter) and
    hatched (static divergence), the least damping ratio as contours, the vertex ω_stab marked on
    the diagonal; ``overlay`` adds other maps' boundaries and vertices.  Returns the axes."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.8, 6.0), constrained_layout=True)
    fp, fy = np.meshgrid(smap.f_pitch_hz, smap.f_yaw_hz)
    levels = [-0.05, -0.02, 0.0, 0.02, 0.05, 0.1, 0.2]
    cs = ax.contour(fp, fy, smap.damping_ratio, levels=levels, colors="0.55", linewidths=0.6)
    ax.clabel(cs, fontsize=6, fmt="ζ=%.2f")
    ax.contourf(fp, fy, smap.flutter.astype(float), levels=[0.5, 1.5], colors=["tab:red"], alpha=0.35)
    ax.contourf(fp, fy, smap.divergence.astype(float), levels=[0.5, 1.5], colors="none", hatches=["////"])
    ax.contour(fp, fy, (smap.flutter | smap.divergence).astype(float), levels=[0.5], colors="tab:red", linewidths=1.4)
    handles = [plt.Rectangle((0, 0), 1, 1, color="tab:red", alpha=0.35, label=f"whirl flutter ({smap.label})"),
               plt.Rectangle((0, 0), 1, 1, fill=False, hatch="////", label="static divergence")]
    ax.plot(smap.f_pitch_hz, smap.f_pitch_hz, color="0.3", lw=0.6, ls=":")
    if math.isfinite(smap.f_stab_hz):
        (h,) = ax.plot([smap.f_stab_hz], [smap.f_stab_hz], "o", color="tab:red", mec="k",
                       label=f"ω_stab/2π = {smap.f_stab_hz:.3f} Hz ({smap.critical_whirl} whirl)")
        handles.append(h)
    colors = ["tab:blue", "tab:green", "tab:purple", "tab:orange"]
    for other, color in zip(overlay, colors):
        ax.contour(fp, fy, (other.flutter | other.divergence).astype(float), levels=[0.5], colors=color,
                   linewidths=1.2, linestyles="--")
        if math.isfinite(other.f_stab_hz):
            (h,) = ax.plot([other.f_stab_hz], [other.f_stab_hz], "s", color=color, mec="k",
                           label=f"{other.label}: {other.f_stab_hz:.3f} Hz")
        else:
            (h,) = ax.plot([], [], "--", color=color, label=f"{other.label}: no vertex in range")
        handles.append(h)
    ax.set_xlabel("pitch support frequency f_pitch [Hz]")
    ax.set_ylabel("yaw support frequency f_yaw [Hz]")
    ax.set_aspect("equal")
    ax.grid(True, lw=0.3)
    ax.legend(handles=handles, fontsize=7, loc="upper right")
    ax.set_title("Simplified pylon model: unstable region and vertex", fontsize=9)
    return ax


def _mode_palette() -> list:
    """The colours of the modes in V-g/V-f charts: tab10 without its red (the flutter point's
    marker) and grey (the modes left uncoloured), then the light shades of the same eight."""
    dark, pairs = plt.get_cmap("tab10").colors, plt.get_cmap("tab20").colors
    kept = [i for i in range(10) if i not in (3, 7)]
    return [dark[i] for i in kept] + [pairs[2 * i + 1] for i in kept]


def mode_colours(label_lists) -> dict:
    """One colour per mode label over several panels or results (``label_lists``: each one's
    labels), in order of first appearance: a mode keeps its colour in every panel, and different
    modes get different colours (16 of them before the palette repeats)."""
    palette = _mode_palette()
    out = {}
    for labels in label_lists:
        for label in labels:
            if label not in out:
                out[label] = palette[len(out) % len(palette)]
    return out


def _mode_handles(colours: dict, drawn, critical=()) -> list:
    """Legend handles of the labels in ``drawn`` (once each, in the colour map's order), the
    critical ones thick as they are drawn."""
    return [plt.Line2D([], [], color=c, lw=2.4 if label in critical else 1.0, label=label)
            for label, c in colours.items() if label in drawn]


def _vg_labels(result, n_label: int) -> list:
    """The modes ``plot_vg`` colours: the critical one and the ``n_label`` least damped, in the
    sweep's order."""
    sweep = result.sweep
    least = set(np.argsort(np.min(sweep.damping_ratio, axis=0))[:n_label])
    return [label for j, label in enumerate(sweep.labels) if j in least or label == result.critical_label]


def vg_colours(results, n_label: int = 6) -> dict:
    """The colour map of ``plot_vg`` shared by several aircraft sweeps drawn side by side: each
    one's critical and ``n_label`` least damped modes, a colour per label."""
    return mode_colours(_vg_labels(r, n_label) for r in results)


def plot_vg(result, axes=None, n_label: int = 6, damping: str = "zeta", colours: dict | None = None):
    """V-g and V-f diagrams of an aircraft p-k sweep: damping and frequency of every tracked elastic
    mode against airspeed, the least damped modes in colour (a colour per mode label, the same in
    both panels), the rest grey, the critical mode thick and named, the flutter point marked.
    ``damping`` "zeta" draws ζ = −Re p/|p| (positive stable), "g" Nastran's g = 2 Re p/Im p
    (positive unstable).  ``colours`` (label → colour, e.g. ``vg_colours`` of several results
    drawn side by side) colours the modes it names, so that a mode has one colour in every panel;
    by default this result's critical and ``n_label`` least damped modes.  Returns the (2,) axes."""
    sweep = result.sweep
    if axes is None:
        fig, axes = plt.subplots(2, 1, figsize=(8, 8), sharex=True, constrained_layout=True)
    ax_g, ax_f = axes
    V = sweep.airspeed_m_s
    zeta, freq = sweep.damping_ratio, sweep.frequency_hz
    if colours is None:
        colours = mode_colours([_vg_labels(result, n_label)])
    if damping == "g":  # Nastran's g = 2 Re p / Im p, positive unstable
        zeta = 2.0 * sweep.p.real / np.maximum(np.abs(sweep.p.imag), 1e-300)
    drawn = set()
    for grey in (True, False):  # the grey modes first, under the coloured ones
        for j, label in enumerate(sweep.labels):
            if (label in colours) == grey:
                continue
            if grey:
                style = dict(color="0.8", lw=0.6)
            else:
                style = dict(color=colours[label], lw=2.4 if label == result.critical_label else 1.0)
                drawn.add(label)
            ax_g.plot(V, zeta[:, j], **style)
            ax_f.plot(V, freq[:, j], **style)
    if result.critical_label is not None:
        ax_g.plot([result.V_F_m_s], [0.0], "o", color="tab:red", mec="k")
        ax_f.plot([result.V_F_m_s], [result.flutter_frequency_hz], "o", color="tab:red", mec="k")
        left = result.V_F_m_s > 0.5 * (V[0] + V[-1])  # the text on the side with room for it
        ax_g.annotate(f"V_F = {result.V_F_m_s:.1f} m/s, {result.flutter_frequency_hz:.2f} Hz\n"
                      f"{result.critical_label}", (result.V_F_m_s, 0.0), xytext=(-8 if left else 8, 10),
                      textcoords="offset points", ha="right" if left else "left", fontsize=8)
    ax_g.axhline(0.0, color="k", lw=0.7)
    if damping == "g":
        ax_g.set_ylabel("g = 2 Re p / Im p [-] (positive: unstable)")
        ax_g.set_ylim(max(-0.5, np.min(zeta) - 0.01), min(0.1, np.max(zeta) + 0.01))
    else:
        ax_g.set_ylabel("damping ratio ζ [-]")
        ax_g.set_ylim(max(-0.05, np.min(zeta) - 0.005), min(0.25, np.max(zeta) + 0.01))
    ax_f.set_ylabel("frequency [Hz]")
    ax_f.set_xlabel("true airspeed [m/s]")
    ax_f.set_ylim(0, min(np.max(freq) * 1.05, 20.0))
    for ax in axes:
        ax.grid(True, lw=0.4)
    critical = {result.critical_label} if result.critical_label else set()
    ax_g.legend(handles=_mode_handles(colours, drawn, critical), fontsize=7, ncol=2, loc="upper left")
    ax_g.set_title(f"p-k sweep, {result.propeller or 'no propellers'} (thick: the critical mode)", fontsize=9)
    return np.asarray(axes)


_BLADE_COLOURS = {"rigid": "tab:blue", "elastic": "tab:orange"}
_SYMBOLS = {"Cy_theta": "C_{y\\theta}", "Cz_theta": "C_{z\\theta}", "Cm_theta": "C_{m\\theta}",
            "Cn_theta": "C_{n\\theta}", "Cy_q": "C_{yq}", "Cz_q": "C_{zq}", "Cm_q": "C_{mq}", "Cn_q": "C_{nq}"}


def _grouped_bars(ax, table, value, ylabel: str, bound=None):
    """Bars of ``value(row)`` per variant, rigid and elastic side by side; missing values are
    left out (a variant defined for one blade model only, no vertex, no flutter).  Where the value
    is missing and ``bound(row)`` gives a lower bound, a hatched bar with an arrow shows it."""
    names = table.variants
    x = np.arange(len(names))
    width = 0.38
    for k, blades in enumerate(("rigid", "elastic")):
        heights = np.full(len(names), np.nan)
        bounds = np.full(len(names), np.nan)
        for i, name in enumerate(names):
            try:
                row = table.row(name, blades)
            except KeyError:
                continue
            heights[i] = value(row)
            if bound is not None and not np.isfinite(heights[i]):
                bounds[i] = bound(row)
        xs = x + (k - 0.5) * width
        ok = np.isfinite(heights)
        if np.any(ok):
            ax.bar(xs[ok], heights[ok], width, color=_BLADE_COLOURS[blades], label=blades)
        for i in np.flatnonzero(~ok & ~np.isfinite(bounds)):
            if any(r.result.variant == names[i] and r.result.blades == blades for r in table.rows) or \
                    f"{names[i]}-{blades}" in table.failures:
                ax.annotate("n/a", (xs[i], 0.0), ha="center", va="bottom", fontsize=6, color=_BLADE_COLOURS[blades],
                            rotation=90)
        if np.any(np.isfinite(bounds)):
            ok = np.isfinite(bounds)
            ax.bar(xs[ok], bounds[ok], width, facecolor="none", edgecolor=_BLADE_COLOURS[blades], hatch="///",
                   label=f"{blades}: at least (no flutter in range)")
            ax.plot(xs[ok], bounds[ok], "^", color=_BLADE_COLOURS[blades], ms=6)
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel(ylabel)
    ax.grid(True, axis="y", lw=0.4)
    ax.set_xlim(-0.7, len(names) - 0.3)
    return ax


def plot_sensitivity_derivatives(table, names, axes=None):
    """Relative change [%] of the pitch derivatives ``names`` against the nominal blade, a panel
    per derivative; returns the axes."""
    if axes is None:
        fig, axes = plt.subplots(2, 3, figsize=(15, 8.5), constrained_layout=True)
    for ax, name in zip(np.ravel(axes), names):
        _grouped_bars(ax, table, lambda r, n=name: 100.0 * r.d_derivatives[n], "relative change [%]")
        ax.set_title(f"$\\Delta {_SYMBOLS[name]}$")
    np.ravel(axes)[0].legend(fontsize=8)
    np.ravel(axes)[0].figure.suptitle(f"Propeller derivatives at the reference point — study {table.study.name}, "
                                      f"{table.study.aero_model} aerodynamics")
    return axes


def plot_sensitivity_bars(table, which: str, ax=None):
    """Δω_stab [%] of the pylon model (``which="pylon"``) or ΔV_F [m/s] of the aircraft
    (``"aircraft"``) per variant, rigid and elastic side by side; returns the axes."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(11, 5), constrained_layout=True)
    if which == "pylon":
        _grouped_bars(ax, table, lambda r: 100.0 * r.d_omega_stab, "$\\Delta\\omega_{stab}$ [%]  (> 0: less stable)")
        ax.set_title(f"Simplified pylon model: change of the stability vertex — study {table.study.name}")
    else:
        _grouped_bars(ax, table, lambda r: r.dV_F_m_s, "$\\Delta V_F$ [m/s]  (< 0: less stable)",
                      bound=lambda r: r.dV_F_bound_m_s)
        ax.set_title(f"Generic twin turboprop: change of the flutter speed — study {table.study.name}")
    ax.legend(fontsize=8)
    return ax


def plot_transient(modes, axes=None):
    """Pitch and yaw of a free-decay run with the fitted whirl modes overlaid (fitted window
    shaded); returns the axes."""
    tr = modes.transient
    if axes is None:
        fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True, constrained_layout=True)
    t0, t1 = modes.window_s
    t = tr.time_s[(tr.time_s >= t0) & (tr.time_s <= t1)]
    fitted = modes.fit.reconstruct(t - t0)
    text = ", ".join(f"{f:.3f} Hz ζ = {z:+.4f} ({w or 'static'})"
                     for f, z, w in zip(modes.frequency_hz, modes.damping_ratio, modes.whirl))
    for ax, c, name in zip(axes, range(2), ("pitch θ", "yaw ψ")):
        ax.plot(tr.time_s, 1e3 * tr.angles_rad[:, c], color="0.6", lw=0.8, label="simulation")
        ax.plot(t, 1e3 * fitted[c], color="tab:red", lw=0.9, ls="--", label="fitted whirl modes")
        ax.axvspan(t0, t1, color="tab:blue", alpha=0.05)
        ax.set_ylabel(f"{name} [mrad]")
        ax.grid(True, lw=0.4)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[0].set_title(f"{tr.label}, f_pitch = {tr.f_pitch_hz:g} Hz, f_yaw = {tr.f_yaw_hz:g} Hz\n{text}", fontsize=9)
    axes[-1].set_xlabel("time [s]")
    return axes


def plot_validation_sweep(sweep, ax=None):
    """Damping ratio of the two whirl modes against f_pitch = f_yaw from the direct time simulation
    (markers) and the TM method (lines), with both stability boundaries; returns the axes."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    for j, colour in enumerate(("tab:blue", "tab:orange")):
        whirl = sweep.whirl_tm[0, j]
        name = f"{whirl} whirl" if whirl else ("lower mode", "upper mode")[j]
        ax.plot(sweep.f_hz, sweep.tm[:, j], color=colour, lw=1.2, label=f"TM, {name}")
        ax.plot(sweep.f_hz, sweep.time_domain[:, j], "o", color=colour, mfc="none", label=f"time domain, {name}")
    ax.axhline(0.0, color="0.3", lw=0.6)
    for value, style, name in ((sweep.omega_stab_tm_rad_s, "-", "TM"),
                               (sweep.omega_stab_time_domain_rad_s, "--", "time domain")):
        if math.isfinite(value):
            ax.axvline(value / (2 * math.pi), color="tab:red", ls=style, lw=0.8,
                       label=f"ω_stab {name} = {value:.2f} rad/s")
    ax.set_xlabel("support frequency f_pitch = f_yaw [Hz]")
    ax.set_ylabel("damping ratio ζ [-]  (< 0: unstable)")
    ax.set_title(sweep.label, fontsize=9)
    ax.grid(True, lw=0.4)
    ax.legend(fontsize=8)
    return ax


def plot_flap_grid(table, panels):
    """The flap study: ω_stab against ν_β, one line per ζ_β, one panel per hub ``(title, type, e)``
    of ``panels`` (rows of ``table.grid(type, e)``); filled markers for backward whirl, open for
    forward.  Returns the figure."""
    fig, axes = plt.subplots(1, len(panels), figsize=(13, 4.4), sharey=True, constrained_layout=True)
    for ax, (title, kind, e) in zip(np.ravel(axes), panels):
        for zeta, rows in sorted(table.grid(kind, e).items()):
            nu = [r.frequency_ratio for r in rows]
            w = [r.result.omega_stab_rad_s for r in rows]
            line, = ax.plot(nu, w, "-", lw=1, label=f"ζ_β = {zeta:g}")
            for x, y, r in zip(nu, w, rows):
                filled = r.result.critical_whirl == "backward"
                ax.plot(x, y, "o", ms=5, color=line.get_color(), mfc=line.get_color() if filled else "white")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("flap frequency ratio ν_β [-]")
        ax.grid(True, lw=0.4)
    np.ravel(axes)[0].set_ylabel("ω_stab [rad/s]  (filled: backward whirl, open: forward)")
    labelled = [ax for ax in np.ravel(axes) if ax.get_legend_handles_labels()[0]]
    if labelled:
        labelled[-1].legend(fontsize=8)
    return fig


def plot_flap_one_at_a_time(table, base):
    """The flap study: ω_stab against precone and against δ3 about the hub ``base`` (rows of
    ``table.rows`` with its type, e, ν_β and ζ_β).  Returns the figure."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True, constrained_layout=True)
    rows = [r for r in table.rows if (r.hub.type, r.hub.hinge_radius_m, r.hub.damping_ratio) ==
            (base.type, base.hinge_radius_m, base.damping_ratio) and abs(r.frequency_ratio - base.frequency_ratio) < 1e-9]
    for ax, field, other, label in ((axes[0], "precone_deg", "delta3_deg", "precone β_p [deg]"),
                                    (axes[1], "delta3_deg", "precone_deg", "δ3 [deg]")):
        line = sorted((r for r in rows if getattr(r.hub, other) == 0.0), key=lambda r: getattr(r.hub, field))
        ax.plot([getattr(r.hub, field) for r in line], [r.result.omega_stab_rad_s for r in line], "o-")
        ax.set_xlabel(label)
        ax.grid(True, lw=0.4)
    axes[0].set_ylabel("ω_stab [rad/s]")
    fig.suptitle(f"{base.type}, e = {base.hinge_radius_m:g} m, ν_β = {base.frequency_ratio:g}, "
                 f"ζ_β = {base.damping_ratio:g}", fontsize=10)
    return fig


def _thrust_lines(ax, series, y_of, ylabel):
    for (aero, blades), rows in sorted(series.items()):
        x = [r.result.thrust_N / 1e3 for r in rows]
        y = [y_of(r) for r in rows]
        ax.plot(x, y, "-o" if aero == "unsteady" else "--s", ms=4, lw=1, label=f"{blades}, {aero}")
    ax.set_xlabel("thrust at the reference point [kN]")
    ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.4)


def plot_thrust_derivatives(table, names):
    """The thrust study: each pitch derivative of ``names`` against the reference thrust, a line per
    blade and aerodynamic model.  Returns the figure."""
    fig, axes = plt.subplots(2, 4, figsize=(14, 6.5), constrained_layout=True)
    series = table.series()
    for ax, name in zip(axes.ravel(), names):
        _thrust_lines(ax, series, lambda r, n=name: r.result.derivatives[n], name)
    axes.ravel()[0].legend(fontsize=7)
    return fig


def plot_thrust_stability(table):
    """The thrust study: ω_stab and V_F against the reference thrust.  Returns the figure."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    series = table.series()
    _thrust_lines(axes[0], series, lambda r: r.result.omega_stab_rad_s, "pylon ω_stab [rad/s]")
    _thrust_lines(axes[1], series, lambda r: r.result.V_F_m_s, "aircraft V_F [m/s] (power held)")
    axes[0].legend(fontsize=8)
    return fig


def _wingtip_caption(r) -> str:
    if r.trim == "collective":
        what = f"pitch {r.collective_offset_deg:+g}°"
    elif r.rpm_fraction != 1.0:
        what = f"{100 * r.rpm_fraction:g} % rpm"
    else:
        what = f"mounts {100 * r.nacelle_stiffness_scale:g} %"
    bound = "≤ " if r.unstable_from_start else ""
    flutter = f"V_F {bound}{r.V_F_m_s:.1f} m/s" if np.isfinite(r.V_F_m_s) else "no flutter"
    return f"{what}\n{flutter}"


def plot_wingtip_sweeps(rows, title: str, f_max_hz: float = 25.0):
    """V-g (top) and V-f (bottom) of each configuration of a wingtip-study group, one column each:
    the tracked modes below ``f_max_hz`` at the lowest airspeed, a colour per mode label shared by
    every column (the configurations' modes differ in order and in kind), the critical one thick,
    the flutter point marked, one legend of every mode drawn below the panels."""
    n = len(rows)
    fig, axes = plt.subplots(2, n, figsize=(2.6 * n + 1.0, 6.6), sharex="col", sharey="row", squeeze=False,
                             constrained_layout=True)
    shown = []  # per column: (index, label) of the modes drawn
    for row in rows:
        s = row.result.sweep
        freq = np.asarray(s["frequency_hz"])
        shown.append([(j, label) for j, label in enumerate(s["labels"]) if freq[0, j] <= f_max_hz])
    colours = mode_colours([label for _, label in modes] for modes in shown)
    for col, (row, modes) in enumerate(zip(rows, shown)):
        r = row.result
        s = r.sweep
        V = np.asarray(s["airspeed_m_s"])
        zeta, freq = np.asarray(s["damping_ratio"]), np.asarray(s["frequency_hz"])
        ax_g, ax_f = axes[0, col], axes[1, col]
        for j, label in modes:
            style = dict(color=colours[label], lw=2.6 if label == r.critical_mode else 1.0)
            ax_g.plot(V, zeta[:, j], **style)
            ax_f.plot(V, freq[:, j], **style)
        if np.isfinite(r.V_F_m_s):
            ax_g.plot([r.V_F_m_s], [0.0], "o", color="tab:red", mec="k")
        ax_g.axhline(0.0, color="k", lw=0.7)
        ax_g.set_title(_wingtip_caption(r), fontsize=8)
        ax_f.set_xlabel("airspeed [m/s]")
        for ax in (ax_g, ax_f):
            ax.grid(True, lw=0.4)
    axes[0, 0].set_ylabel("damping ratio ζ [-]")
    axes[1, 0].set_ylabel("frequency [Hz]")
    axes[0, 0].set_ylim(-0.03, 0.15)
    axes[1, 0].set_ylim(0.0, f_max_hz)
    if colours:  # thin handles: a mode critical in one column is an ordinary line in another
        fig.legend(handles=_mode_handles(colours, set(colours)), loc="outside lower center", fontsize=7,
                   ncol=min(len(colours), 5))
    fig.suptitle(f"{title} — thick: the critical mode, ●: the flutter point", fontsize=10)
    return fig


def plot_explain(out: dict, ax=None):
    """``tmflutter explain``: each derivative's contribution to the change against a reference (with
    the actual change and the residual), or, for one configuration, the gradient times the
    derivative's own size (the change a 100 % change of it would make, to first order)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    unit = "rad/s" if out["quantity"] == "omega_stab_rad_s" else "m/s"
    symbol = "ω_stab" if out["quantity"] == "omega_stab_rad_s" else "V_F"
    if "contributions" in out:
        names = sorted(out["contributions"], key=lambda n: -abs(out["contributions"][n]))[:10]
        values = [out["contributions"][n] for n in names] + [out["residual"], out["actual_change"]]
        labels = names + ["residual", "actual Δ"]
        ax.set_ylabel(f"share of Δ{symbol} [{unit}]")
    else:
        scaled = {n: out["gradient"][n] * out["derivatives"][n] for n in out["gradient"]}
        names = sorted(scaled, key=lambda n: -abs(scaled[n]))[:10]
        values, labels = [scaled[n] for n in names], names
        ax.set_ylabel(f"∂{symbol}/∂C × C [{unit}]")
    colors = ["C0"] * (len(labels) - 2) + ["0.6", "C3"] if "contributions" in out else ["C0"] * len(labels)
    ax.bar(range(len(values)), values, color=colors)
    ax.set_xticks(range(len(values)), labels, rotation=45, ha="right", fontsize=8)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_title(f"{out['model']}: {symbol} = {out['value']:.4g} {unit}", fontsize=10)
    return ax


def plot_interaction_maps(table):
    """Two-parameter maps: one row per pair, Δω_stab [%] and ΔV_F [m/s] as coloured grids, each
    cell with its change and (below) the interaction I.  Returns the figure."""
    pairs = table.plan.pairs
    fig, axes = plt.subplots(len(pairs), 2, figsize=(10, 3.8 * len(pairs)), squeeze=False, constrained_layout=True)
    for row, pair in enumerate(pairs):
        a, b = pair
        va, vb = table.plan.levels_of(a), table.plan.levels_of(b)
        # red is less stable in both: a higher ω_stab, a lower V_F
        for col, (quantity, scale, label, cmap) in enumerate((("d_omega_stab", 100.0, "Δω_stab [%]", "coolwarm"),
                                                              ("dV_F_m_s", 1.0, "ΔV_F [m/s]", "coolwarm_r"))):
            ax = axes[row, col]
            total = scale * table.grid(pair, quantity)
            inter = scale * table.grid(pair, quantity, "interaction")
            finite = total[np.isfinite(total)]
            lim = max(float(np.max(np.abs(finite))) if finite.size else 1.0, 1e-12)
            im = ax.imshow(np.ma.masked_invalid(total).T, origin="lower", cmap=cmap, vmin=-lim, vmax=lim,
                           aspect="auto")
            for i in range(len(va)):
                for j in range(len(vb)):
                    text = "n/a" if not np.isfinite(total[i, j]) else f"{total[i, j]:+.3g}\n({inter[i, j]:+.2g})"
                    ax.text(i, j, text, ha="center", va="center", fontsize=7)
            ax.set_xticks(range(len(va)), [f"{v:.4g}" for v in va])
            ax.set_yticks(range(len(vb)), [f"{v:.4g}" for v in vb])
            ax.set_xlabel(a)
            ax.set_ylabel(b)
            ax.set_title(f"{label}, {a} × {b} (I in brackets; red: less stable)", fontsize=9)
            fig.colorbar(im, ax=ax, shrink=0.8)
    return fig


def plot_morris(table, labels: dict):
    """Morris μ*–σ of each screened output, one panel each, the parameters labelled; the line
    σ = 0.5 μ* dashed (above it: nonlinear or interacting).  Returns the figure."""
    keys = list(labels)
    fig, axes = plt.subplots(1, len(keys), figsize=(5.2 * len(keys), 4.4), squeeze=False, constrained_layout=True)
    for ax, key in zip(axes[0], keys):
        scr = table.effects.get(key)
        ax.set_title(labels[key], fontsize=10)
        if not hasattr(scr, "mu_star"):
            ax.text(0.5, 0.5, f"not computed:\n{scr}", ha="center", va="center", wrap=True, fontsize=8,
                    transform=ax.transAxes)
            ax.set_axis_off()
            continue
        ax.scatter(scr.mu_star, scr.sigma, color="C0")
        for x, y, n in zip(scr.mu_star, scr.sigma, scr.names):
            ax.annotate(n, (x, y), fontsize=8, xytext=(3, 3), textcoords="offset points")
        top = max(float(np.max(scr.mu_star)), 1e-12) * 1.15
        ax.plot([0.0, top], [0.0, 0.5 * top], "k--", lw=0.8, label="σ = 0.5 μ*")
        ax.set_xlim(0.0, top)
        ax.set_ylim(0.0, max(float(np.max(scr.sigma)), 0.5 * top) * 1.15)
        ax.set_xlabel("μ* (per full range)")
        ax.set_ylabel("σ")
        ax.legend(fontsize=8, loc="upper left")
    return fig
