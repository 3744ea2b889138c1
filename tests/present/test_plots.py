"""Mode identity in the multi-panel V-g/V-f charts: a mode's colour follows its label in every
panel, and the legend names each drawn mode once, with that colour.  The lines are told apart by
the made-up data they were drawn from, not by anything the plotting code attaches to them."""

from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import to_rgba

from tmflutter.analysis.aircraft.flutter import AircraftFlutter
from tmflutter.analysis.flutter import FlutterSweep
from tmflutter.present.plots import plot_vg, plot_wingtip_sweeps, vg_colours

matplotlib.use("Agg")

V = np.linspace(60.0, 160.0, 11)


def _curves(labels, seed):
    """Made-up damping ratios and frequencies [Hz], (n_V, n_modes), a distinct curve per mode."""
    rng = np.random.default_rng(seed)
    k = np.arange(len(labels))
    zeta = 0.01 + 0.012 * k[None, :] - rng.uniform(1e-5, 4e-4, len(labels))[None, :] * (V[:, None] - V[0])
    freq = 2.0 + 3.0 * k[None, :] + rng.uniform(-0.01, 0.01, len(labels))[None, :] * (V[:, None] - V[0])
    return zeta, freq


def _which(line, panel_curves):
    """The label whose made-up curve (damping or frequency) this line draws, or None."""
    y = np.asarray(line.get_ydata(), float)
    if len(y) != len(V):
        return None
    for label, (z, f) in panel_curves.items():
        if np.allclose(y, z) or np.allclose(y, f):
            return label
    return None


def _check_identity(axes_curves, legend_entries, grey=None):
    """Every line of a label has one colour over all panels (a mode grey in one panel is grey in
    all), different labels different colours, and the legend entries (text → colour) are exactly
    the coloured labels drawn, once each."""
    colour_of, greyed = {}, set()
    for ax, curves in axes_curves:
        for line in ax.get_lines():
            label = _which(line, curves)
            if label is None:
                continue
            colour = to_rgba(line.get_color())
            if grey is not None and colour == to_rgba(grey):
                greyed.add(label)
                continue
            colour_of.setdefault(label, set()).add(colour)
    assert colour_of and all(len(c) == 1 for c in colour_of.values()), colour_of
    assert not greyed & set(colour_of), greyed & set(colour_of)
    single = {label: next(iter(c)) for label, c in colour_of.items()}
    assert len(set(single.values())) == len(single)  # different modes, different colours
    texts = [t for t, _ in legend_entries]
    assert sorted(texts) == sorted(single) and len(texts) == len(set(texts))
    for text, colour in legend_entries:
        assert to_rgba(colour) == single[text], text
    return single


def _legend_entries(legend):
    return [(t.get_text(), h.get_color()) for t, h in zip(legend.get_texts(), legend.legend_handles)]


def _wingtip_row(labels, seed, critical, V_F):
    zeta, freq = _curves(labels, seed)
    sweep = {"airspeed_m_s": V, "labels": list(labels), "damping_ratio": zeta, "frequency_hz": freq}
    return SimpleNamespace(result=SimpleNamespace(
        sweep=sweep, critical_mode=critical, V_F_m_s=V_F, trim="windmilling", rpm_fraction=1.0,
        nacelle_stiffness_scale=0.5, collective_offset_deg=float("nan"), unstable_from_start=False))


def test_wingtip_panels_colour_each_mode_by_its_label(tmp_path):
    """Two configurations whose modes come in different orders and label sets, one above the
    chart's 25 Hz (left out)."""
    first = ["wing bending 1", "engine pitch 1", "engine yaw 1", "wing torsion 1", "wing bending 2"]
    second = ["engine yaw 1", "wing bending 1", "engine pitch 2", "wing torsion 1", "fin bending 1", "aileron 1",
              "wing bending 3", "wing torsion 2", "tail 1", "tail 2"]  # the last ones start above 25 Hz
    rows = [_wingtip_row(first, 1, "engine pitch 1", 120.0), _wingtip_row(second, 2, "wing torsion 1", float("nan"))]
    fig = plot_wingtip_sweeps(rows, "made-up sweeps")
    axes = fig.axes[:4]  # subplots (2, 2): row-major
    panels = []
    for col, row in enumerate(rows):
        s = row.result.sweep
        curves = {label: (s["damping_ratio"][:, j], s["frequency_hz"][:, j]) for j, label in enumerate(s["labels"])}
        panels += [(axes[col], curves), (axes[2 + col], curves)]
    drawn = {label for row in rows for label, f in zip(row.result.sweep["labels"], row.result.sweep["frequency_hz"][0])
             if f <= 25.0}
    assert "tail 1" not in drawn and "wing bending 3" in drawn
    colours = _check_identity(panels, _legend_entries(fig.legends[0]))
    assert set(colours) == drawn  # nothing above 25 Hz drawn; every drawn mode in the legend
    fig.savefig(tmp_path / "wingtip.png", dpi=80)


def _flutter(labels, seed, critical):
    zeta, freq = _curves(labels, seed)
    w = 2 * np.pi * freq
    p = w * (-zeta + 1j * np.sqrt(1 - zeta**2))
    sweep = FlutterSweep(V, p, np.zeros((len(V), len(labels), len(labels)), complex), tuple(labels),
                         np.zeros(len(V), int))
    return AircraftFlutter(sweep, 130.0, 5.0, critical, "made-up")


def test_side_by_side_aircraft_sweeps_share_the_mode_colours(tmp_path):
    """Two aircraft results drawn in two columns (as the wingtip notebook does) with the colours of
    ``vg_colours``: a mode has its colour in all four panels; each result's legend lists its
    coloured modes once; the modes neither result colours stay grey."""
    import matplotlib.pyplot as plt
    first = [f"mode {k}" for k in range(8)]
    second = ["mode 3", "mode 0", "extra 1", "mode 1", "mode 7", "mode 2", "extra 2", "mode 4"]
    results = [_flutter(first, 3, "mode 0"), _flutter(second, 4, "extra 1")]
    fig, axes = plt.subplots(2, 2)
    colours = vg_colours(results)
    panels, legend = [], []
    for col, result in enumerate(results):
        result.plot(axes=axes[:, col], colours=colours)
        s = result.sweep
        curves = {label: (s.damping_ratio[:, j], s.frequency_hz[:, j]) for j, label in enumerate(s.labels)}
        panels += [(axes[0, col], curves), (axes[1, col], curves)]
        entries = _legend_entries(axes[0, col].get_legend())
        assert sorted(t for t, _ in entries) == sorted(set(s.labels) & set(colours))
        legend += [e for e in entries if e[0] not in {t for t, _ in legend}]
    single = _check_identity(panels, legend, grey="0.8")
    assert {"mode 0", "extra 1"} <= set(single)  # the critical ones coloured
    fig.savefig(tmp_path / "vg.png", dpi=80)


@pytest.mark.parametrize("n_label", [2, 6])
def test_one_aircraft_sweep_colours_its_panels_alike(n_label):
    """Without a shared map: the critical mode and the ``n_label`` least damped ones coloured, each
    the same in the V-g and the V-f panel, the others grey."""
    labels = [f"mode {k}" for k in range(8)]
    result = _flutter(labels, 5, "mode 4")
    axes = plot_vg(result, n_label=n_label)
    s = result.sweep
    curves = {label: (s.damping_ratio[:, j], s.frequency_hz[:, j]) for j, label in enumerate(s.labels)}
    single = _check_identity([(axes[0], curves), (axes[1], curves)], _legend_entries(axes[0].get_legend()),
                             grey="0.8")
    least = {labels[j] for j in np.argsort(np.min(s.damping_ratio, axis=0))[:n_label]}
    assert set(single) == least | {"mode 4"}
