"""The wingtip case (docs/models.md#the-wingtip-propeller-on-a-semi-span-wing): the semi-span wing with its tip nacelle from the same
builder as the twin, its modes against the published targets, labelled from the mode shapes, and
the nacelle stiffness scale."""

import numpy as np
import pytest

from support import AIRCRAFT_PARAMETERS, ROOT
from tmflutter.analysis.aircraft.build import build_aircraft, structural_modes
from tmflutter.inputs.propeller import load_propeller
from tmflutter.io.hdf5 import read_aircraft_model
from tmflutter.model.trim import rotor_properties

PARAMETERS = ROOT / "aircraft" / "wingtip_semispan.toml"
TARGETS_HZ = {"wing out-of-plane 1": 2.389, "wing in-plane 1": 7.033, "wing out-of-plane 2": 15.19,
              "wing torsion 1": 16.78}


@pytest.fixture(scope="module")
def rotor():
    return rotor_properties(*load_propeller("x3"))


@pytest.fixture(scope="module")
def model():
    return read_aircraft_model(ROOT / "aircraft" / "wingtip_semispan.h5")


def test_first_four_modes_on_the_published_targets(model):
    """The four lowest modes are the wing's out-of-plane, in-plane, second out-of-plane and torsion
    modes, each within 5 % of docs/models.md#the-wingtip-propeller-on-a-semi-span-wing; clamped: no rigid-body mode; one hub."""
    assert not np.any(model.rigid) and model.hub_names == ("hub",)
    assert list(model.labels[:4]) == list(TARGETS_HZ)
    for f, (label, target) in zip(model.frequency_hz[:4], TARGETS_HZ.items()):
        assert f == pytest.approx(target, rel=0.05), label


def test_labels_agree_with_the_hub_motion(model):
    """Independently of the strain-energy labels, from the tip hub's motion (hub frame x forward,
    y right, z down): the out-of-plane modes move it along z more than along x, the in-plane mode
    along x; the torsion mode pitches it (θ) most against rolling it (φ), the first bending mode
    least.  (The second bending and the torsion mode lie 10 % apart and share the nacelle: the
    bending one pitches the hub too, half as much against its roll as the torsion one.)"""
    phi = model.hub_shapes[0]
    x, z, roll, pitch = (np.abs(phi[i, :4]) for i in (0, 2, 3, 4))
    oop1, ip1, oop2, tor1 = range(4)
    assert z[oop1] > x[oop1] and z[oop2] > x[oop2] and x[ip1] > 10 * z[ip1]
    ratio = pitch / np.maximum(roll, 1e-300)
    assert ratio[oop1] < 0.1 < ratio[oop2] < ratio[tor1]


def test_the_committed_file_is_what_the_builder_makes(model, rotor):
    rebuilt = build_aircraft(PARAMETERS, rotor)
    assert rebuilt.labels == model.labels
    np.testing.assert_allclose(rebuilt.frequency_hz, model.frequency_hz, rtol=1e-6)
    assert rebuilt.rotor_angular_momentum == pytest.approx(model.rotor_angular_momentum, rel=1e-12)


def test_nacelle_stiffness_scale_softens_only_the_mounts(rotor):
    """Weakened mounts (the study's 18 % … 5 %) bring the engine modes down toward the whirl band;
    the wing's own first mode barely moves (its tip carries the nacelle either way)."""
    labels, f = structural_modes(PARAMETERS, rotor)
    soft_labels, soft = structural_modes(PARAMETERS, rotor, nacelle_stiffness_scale=0.05)
    first = dict(zip(reversed(labels), reversed(f)))
    first_soft = dict(zip(reversed(soft_labels), reversed(soft)))
    assert first_soft["engine yaw 1"] < 0.5 * first["engine yaw 1"]
    assert first_soft["wing out-of-plane 1"] == pytest.approx(first["wing out-of-plane 1"], rel=0.05)


@pytest.mark.parametrize("scale", ["0", "-1", "nan", "1e3"])
def test_a_bad_nacelle_scale_is_refused(tmp_path, capsys, scale):
    from tmflutter.cli import main
    out = tmp_path / "a.h5"
    assert main(["build-aircraft", str(PARAMETERS), "--nacelle-stiffness-scale", scale, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nacelle stiffness scale must lie in (0, 100]" in err[0]
    assert not out.exists()


def test_the_bare_wing_against_loads_kernel():
    """The semi-span wing alone (no nacelle, no propeller) through the same chain —
    its FE modes, panelaero's doublet lattice and spline (root a plane of symmetry) and our p-k —
    against Loads Kernel's PKMethodRodden on the same M, D, K and Q_hh: flutter speed to 0.5 %.
    Both see Q_hh on the same 8× refined k table (Loads Kernel interpolates linearly in k)."""
    from support.references.loads_kernel import loads_kernel_pk
    from tmflutter.analysis.aircraft.build import semispan_wing_alone
    from tmflutter.analysis.flutter import AerodynamicLoads, ReducedFrequencyTable, pk_sweep
    modes, aero, table = semispan_wing_alone(PARAMETERS)
    n = len(modes.omega_rad_s)
    rho = 0.9629
    M, D, K = np.eye(n), np.diag(2 * table.modal_damping_ratio * modes.omega_rad_s), np.diag(modes.omega_rad_s**2)
    # the bare wing (elastic axis 0.35 c, centre of gravity 0.37 c) flutters in bending–torsion near
    # 585 m/s, far beyond what its Mach-0.23 tables mean: a check of the solvers, not of the wing
    # (swept from 500 m/s: no mode crosses below, measured from 100 m/s)
    speeds = np.arange(500.0, 660.0, 4.0)
    ours = pk_sweep(M, D, K, lambda V: AerodynamicLoads(aero, rho, V), speeds, 1j * modes.omega_rad_s)
    V_F = ours.flutter_point()[0]
    assert np.isfinite(V_F) and speeds[0] < V_F < speeds[-1]
    fine = np.linspace(aero.k_red[1], aero.k_red[-1], 8 * len(aero.k_red))
    lk = loads_kernel_pk(M, D, K, fine, ReducedFrequencyTable(aero).Q(fine), aero.c_ref, rho, speeds)
    zeta = -lk["damping"]
    crossings = [speeds[i] + zeta[i, j] / (zeta[i, j] - zeta[i + 1, j]) * (speeds[i + 1] - speeds[i])
                 for j in range(zeta.shape[1]) for i in range(len(speeds) - 1) if zeta[i, j] >= 0 > zeta[i + 1, j]]
    assert V_F == pytest.approx(min(crossings), rel=5e-3)


def _nacelle_as_pylon(text, rotor, f_pitch, f_yaw, n_modes):
    """A parameter file's nacelle made the pylon model: pivot 1 m behind the hub, centre of gravity
    on it, 200 kg m² about it with the rotor, the mounts at the pylon's support frequencies, no
    structural damping, ``n_modes`` modes."""
    import re
    inertia = 200.0 - rotor["diametral_inertia_kg_m2"] - rotor["mass_kg"] * 1.0**2
    for name, value in (("modal_damping_ratio", 0.0), ("n_modes", n_modes), ("pivot_distance_m", 1.0),
                        ("nacelle_cg_behind_pivot_m", 0.0), ("nacelle_pitch_inertia_kg_m2", inertia),
                        ("mount_pitch_frequency_hz", f_pitch), ("mount_yaw_frequency_hz", f_yaw)):
        text, n = re.subn(rf"^{name} = \S+", f"{name} = {value!r}", text, flags=re.M)
        assert n == 1, name
    return text


def _pylon_limit_parameters(tmp_path, rotor, f_pitch, f_yaw, rotation):
    """The wingtip file as the pylon model: the wing 1e6 times stiffer, no structural damping, the
    nacelle's pivot 1 m behind the hub with its centre of gravity on it, its pitch and yaw inertia
    about the pivot (rotor included) 200 kg m², the mounts at the pylon's support frequencies."""
    import re
    text = PARAMETERS.read_text()
    for name in ("EI_bending_root_N_m2", "EI_bending_tip_N_m2", "EI_inplane_root_N_m2", "EI_inplane_tip_N_m2",
                 "GJ_root_N_m2", "GJ_tip_N_m2"):
        value = float(re.search(rf"^{name} = (\S+)", text, re.M).group(1))
        text = re.sub(rf"^{name} = \S+", f"{name} = {1e6 * value:.6e}", text, flags=re.M)
    text = _nacelle_as_pylon(text, rotor, f_pitch, f_yaw, n_modes=2)
    text = text.replace('propeller = "x3"', 'propeller = "g5"')
    path = tmp_path / f"pylon_limit_{rotation}.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("rotation", ["clockwise", "counterclockwise"])
def test_rigid_wing_limit_is_the_pylon_model(tmp_path, g5, rotation):
    """With the wing rigid, its aerodynamics off and the nacelle made the pylon model
    (pivot, inertia, mount frequencies), the aircraft p-k's whirl roots at 142 m/s are `pylon --at`'s
    at the same support frequencies to 1e-4, whirl direction included, for both rotation senses — a
    check of the hub mode shapes, the axes and the gyroscopic terms of the aircraft coupling."""
    from dataclasses import replace
    from support import cases
    from tmflutter.analysis.aircraft.flutter import aircraft_flutter, hub_whirl
    from tmflutter.analysis.pylon import pylon_modes
    from tmflutter.identify import identify
    from tmflutter.inputs.pylon import PylonModel
    prop, settings = g5
    prop = replace(prop, rotation=rotation)
    ops = [replace(prop.reference, airspeed_m_s=v) for v in (140.0, 142.0)]  # the coupling wants two airspeeds
    tm = identify(cases(prop, replace(settings, record_s=0.5, df_hz=0.5), "rigid", "quasi-steady", ops))
    f_pitch, f_yaw = 6.0, 7.0
    rotor = rotor_properties(prop, settings)
    model = build_aircraft(_pylon_limit_parameters(tmp_path, rotor, f_pitch, f_yaw, rotation), rotor)
    model = replace(model, Q_gen=np.zeros_like(model.Q_gen))
    assert list(model.labels) == ["engine pitch 1", "engine yaw 1"]
    flutter = aircraft_flutter(model, np.array([142.0]), tm)
    pylon = pylon_modes(tm, PylonModel(), f_pitch, f_yaw, op=1)
    ours = sorted(zip(flutter.sweep.p[0], [hub_whirl(model, flutter.sweep.vectors[0, :, j])[0] for j in range(2)]),
                  key=lambda t: abs(t[0].imag))
    theirs = sorted(zip(pylon.result.p, pylon.whirl), key=lambda t: abs(t[0].imag))
    for (p_a, w_a), (p_p, w_p) in zip(ours, theirs):
        p_a = complex(p_a.real, abs(p_a.imag))  # the upper half-plane root of each pair
        p_p = complex(p_p.real, abs(p_p.imag))
        assert abs(p_a - p_p) <= 1e-4 * abs(p_p), (p_a, p_p)
        assert w_a == w_p


def _hub_circling(model, p, vector):
    """The sense in which the hub's axis circles over one period of the mode ``vector`` e^{pt},
    from its sampled motion (y ∝ ψ, z ∝ −θ in the hub frame; ⟨y ż − z ẏ⟩ about +x), against the
    rotor's spin: 'forward', 'backward' or None — independent of the library's formula."""
    t = np.linspace(0.0, 2 * np.pi / abs(p.imag), 400)
    motion = np.real(np.outer(model.hub_shapes[0] @ vector, np.exp(1j * abs(p.imag) * t)))
    y, z = motion[5], -motion[4]
    area = np.trapezoid(y * np.gradient(z, t) - z * np.gradient(y, t), t)
    if abs(area) < 1e-9 * np.trapezoid(y * y + z * z, t) * abs(p.imag):
        return None
    return "forward" if np.sign(area) == model.spin_sign else "backward"


@pytest.mark.parametrize("rotation", ["clockwise", "counterclockwise"])
def test_without_rotation_only_the_wing_with_rotation_the_whirl(tmp_path, rotation):
    """On weakened (5 %) mounts, propeller aerodynamics off: without rotation (no
    gyroscopic coupling, zero H) the p-k roots are the bare wing-and-nacelle's and the engine modes do
    not whirl (the hub's axis swings in a plane); with the rotor turning the engine modes become
    whirl modes, the lower backward and the upper forward, by the library's whirl formula and by the
    hub's sampled motion alike, for both rotation senses."""
    from dataclasses import replace
    from tmflutter.analysis.aircraft.flutter import aircraft_flutter, hub_whirl
    from tmflutter.io.hdf5 import read_transfer_matrix
    prop, settings = load_propeller("x3")
    prop = replace(prop, rotation=rotation)
    rotor = rotor_properties(prop, settings)
    turning = build_aircraft(PARAMETERS, rotor, nacelle_stiffness_scale=0.05)
    still = replace(turning, gyroscopic=np.zeros_like(turning.gyroscopic))
    speeds = np.array([60.0, 77.2])
    # a zero propeller H on the model's airspeeds (its other fields from a real file's shape)
    from support import cases
    from tmflutter.identify import identify
    ops = [replace(prop.reference, airspeed_m_s=v) for v in speeds]
    tm = identify(cases(prop, replace(settings, record_s=0.3, df_hz=0.5), "rigid", "quasi-steady", ops))
    zero = replace(tm, H=np.zeros_like(tm.H))
    bare = aircraft_flutter(still, speeds, density_kg_m3=prop.reference.density_kg_m3)  # 8000 ft, as the file's
    with_zero = aircraft_flutter(still, speeds, zero)
    assert np.max(np.abs(bare.sweep.p - with_zero.sweep.p)) <= 1e-10 * np.max(np.abs(bare.sweep.p))
    # the whirl directions, the wing's aerodynamics off as well (its damping would make every mode a
    # little elliptic): still, the engine modes swing in planes; turning, they whirl
    quiet = replace(still, Q_gen=np.zeros_like(still.Q_gen))
    planar = aircraft_flutter(quiet, speeds, zero)
    engine = [j for j, label in enumerate(planar.sweep.labels) if label.startswith("engine")]
    assert len(engine) == 2
    for j in engine:
        assert hub_whirl(quiet, planar.sweep.vectors[-1, :, j]) == [None]
        assert _hub_circling(quiet, planar.sweep.p[-1, j], planar.sweep.vectors[-1, :, j]) is None
    turning = replace(turning, Q_gen=np.zeros_like(turning.Q_gen))
    spinning = aircraft_flutter(turning, speeds, zero)
    low, high = sorted(engine, key=lambda j: spinning.sweep.frequency_hz[-1, j])
    for j, expected in ((low, "backward"), (high, "forward")):
        v, p = spinning.sweep.vectors[-1, :, j], spinning.sweep.p[-1, j]
        assert hub_whirl(turning, v) == [expected]
        assert _hub_circling(turning, p, v) == expected


def _twin_limit_parameters(tmp_path, rotor, f_pitch, f_yaw):
    """The generic twin as two pylon models: the airframe 100 times heavier and 1e4 times stiffer (its
    elastic modes 10 times higher, its rigid-body motion 1 % of what the engines' reaction makes), no
    structural damping, each nacelle the pylon model (pivot 1 m behind the hub, centre of gravity on
    it, 200 kg m² about it with the rotor, the mounts at the pylon's support frequencies)."""
    import re
    text = AIRCRAFT_PARAMETERS.read_text()
    stiff = ("EI_vertical_N_m2", "EI_lateral_N_m2", "GJ_N_m2", "EI_bending_root_N_m2", "EI_bending_tip_N_m2",
             "EI_inplane_root_N_m2", "EI_inplane_tip_N_m2", "GJ_root_N_m2", "GJ_tip_N_m2", "EI_bending_N_m2",
             "EI_inplane_N_m2")
    heavy = ("mass_root_kg_m", "mass_tip_kg_m", "mass_kg_m")

    def scaled(name, factor):
        def one(m):
            return f"{name} = {factor * float(m.group(1)):.6e}"
        return one
    for names, factor in ((stiff, 1e4), (heavy, 1e2)):
        for name in names:
            text, n = re.subn(rf"^{name} = (\S+)", scaled(name, factor), text, flags=re.M)
            assert n >= 1, name
    fuselage = re.search(r"^mass_kg = \[([^\]]*)\]", text, re.M)
    masses = ", ".join(f"{1e2 * float(x):.6e}" for x in fuselage.group(1).split(","))
    text = text[:fuselage.start()] + f"mass_kg = [{masses}]" + text[fuselage.end():]
    text = _nacelle_as_pylon(text, rotor, f_pitch, f_yaw, n_modes=10)
    path = tmp_path / "twin_limit.toml"
    path.write_text(text)
    return path


def test_the_twin_s_hubs_in_the_rigid_airframe_limit_are_two_pylon_models(tmp_path, g5):
    """The generic twin's half: its airframe made nearly rigid and immovable (100 times
    the mass, 1e4 the stiffness: the builder's limits stop more), its aerodynamics off and each nacelle made the pylon model, the four
    engine roots of the aircraft p-k at 142 m/s are `pylon --at`'s two, each once per hub pair
    (symmetric and antisymmetric) to 1e-4, with the pylon's whirl direction at both hubs — a check
    of the twin's hub mode shapes (the port hub mirrored), axes and gyroscopic terms."""
    from dataclasses import replace
    from support import cases
    from tmflutter.analysis.aircraft.flutter import aircraft_flutter, hub_whirl
    from tmflutter.analysis.pylon import pylon_modes
    from tmflutter.identify import identify
    from tmflutter.inputs.pylon import PylonModel
    prop, settings = g5
    ops = [replace(prop.reference, airspeed_m_s=v) for v in (140.0, 142.0)]
    tm = identify(cases(prop, replace(settings, record_s=0.5, df_hz=0.5), "rigid", "quasi-steady", ops))
    f_pitch, f_yaw = 6.0, 7.0
    rotor = rotor_properties(prop, settings)
    model = build_aircraft(_twin_limit_parameters(tmp_path, rotor, f_pitch, f_yaw), rotor)
    model = replace(model, Q_gen=np.zeros_like(model.Q_gen))
    elastic = [lab for lab, rigid in zip(model.labels, model.rigid) if not rigid]
    assert len(elastic) == 4 and all("engine" in lab for lab in elastic), model.labels
    flutter = aircraft_flutter(model, np.array([142.0]), tm)
    pylon = pylon_modes(tm, PylonModel(), f_pitch, f_yaw, op=1)
    theirs = sorted(zip(pylon.result.p, pylon.whirl), key=lambda t: abs(t[0].imag))
    ours = sorted(((p, hub_whirl(model, flutter.sweep.vectors[0, :, j])) for j, p in enumerate(flutter.sweep.p[0])),
                  key=lambda t: abs(t[0].imag))
    for k, (p_a, whirls) in enumerate(ours):
        p_p, w_p = theirs[k // 2]
        p_a, p_p = complex(p_a.real, abs(p_a.imag)), complex(p_p.real, abs(p_p.imag))
        assert abs(p_a - p_p) <= 1e-4 * abs(p_p), (k, p_a, p_p)
        assert all(w == w_p for w in whirls), (k, whirls, w_p)
