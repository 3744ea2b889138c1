"""Command line: each subcommand parses, builds the inputs, calls one library function, prints.

Human output and progress go to stderr; ``--json`` prints one JSON object on stdout.  Errors exit
non-zero with one clear line (a traceback only with ``--debug``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

import numpy as np
from dataclasses import replace
from pathlib import Path

from . import __version__
from .errors import InputError, TmflutterError


def _err(*lines: str) -> None:
    for line in lines:
        print(line, file=sys.stderr)


def _json_text(out) -> str:
    """One JSON object; never NaN or Infinity (the results give None where a number does not exist —
    anything else non-finite is refused)."""
    try:
        return json.dumps(out, allow_nan=False)
    except ValueError:
        raise InputError("the result holds a non-finite number: refusing to print it as JSON") from None


def _print_json(out) -> None:
    print(_json_text(out))


def _finish(args, out, plot=None) -> None:
    """The outputs of a command, all or nothing: the JSON text checked first, then the plot file,
    then the JSON on stdout."""
    text = _json_text(out) if args.json else None
    if plot is not None:
        _save_plot(plot(), args.plot)
    if text is not None:
        print(text)


# Arguments that name input files (with the kind of shipped model a bare name stands for): an output
# may be none of them.
_INPUT_ARGUMENTS = (("propeller", "propeller"), ("variants", None), ("file", None), ("overlay", None),
                    ("reference", None), ("transfer_matrix", None), ("parameters", "aircraft parameters"),
                    ("pylon_model", "pylon"), ("aircraft_model", "aircraft model"))


def _inputs(args) -> list:
    """The input files of a command line (shipped names resolved), the variants file beside the
    propeller, and every shipped model (package data is never an output)."""
    from .inputs.variants import variants_path
    from .io.shipped import locate, shipped_files
    out = list(shipped_files())
    if getattr(args, "propeller", None) or args.command in ("build-aircraft", "sensitivity"):
        try:
            out.append(variants_path(args.propeller, getattr(args, "variants", None)))
        except InputError:
            pass
    arguments = list(_INPUT_ARGUMENTS) + [("model", "aircraft model" if args.command == "aircraft" else "pylon")]
    for name, kind in arguments:
        value = getattr(args, name, None)
        for given in value if isinstance(value, list) else [value]:
            if not given:
                continue
            try:
                out.append(locate(given, kind) if kind else Path(given))
            except InputError:
                out.append(Path(given))  # refused by its reader, later
    return out


def _load_cases(args) -> list:
    """The cases of the common arguments: the propeller (variant applied) with its blade and
    aerodynamic model and settings, at each operating point asked for."""
    from .inputs.case import Case
    from .inputs.propeller import OperatingPoint, load_propeller
    from .inputs.variants import find_variant, load_variants, variants_path
    from .units import rpm_to_rad_s
    prop, settings = load_propeller(args.propeller)
    variants_file = variants_path(args.propeller, args.variants)
    if args.variants or args.variant != "nominal" or variants_file.exists():
        if not variants_file.exists():
            raise InputError(f"variants file {variants_file} does not exist")
        variant = find_variant(load_variants(variants_file), args.variant)
        prop = variant.apply(prop, args.blades)
    ref = prop.reference
    rotor_speed = rpm_to_rad_s(args.rpm) if getattr(args, "rpm", None) is not None else ref.rotor_speed_rad_s
    density = args.density if getattr(args, "density", None) is not None else ref.density_kg_m3
    speeds = getattr(args, "airspeed", None) or [ref.airspeed_m_s]
    if len(set(speeds)) != len(speeds):
        raise InputError("--airspeed lists an airspeed twice: each operating point once")
    trim, target = ref.trim, ref.trim_target
    if getattr(args, "trim", None) is not None:
        from .inputs.propeller import parse_trim
        trim, target = parse_trim(args.trim)
    ops = [OperatingPoint(airspeed_m_s=v, rotor_speed_rad_s=rotor_speed, density_kg_m3=density,
                          speed_of_sound_m_s=ref.speed_of_sound_m_s, trim=trim, trim_target=target) for v in speeds]
    if getattr(args, "timestep", None) is not None:
        field = "elastic_timestep_s" if args.blades == "elastic" else "timestep_s"
        settings = replace(settings, **{field: args.timestep})
    aero = getattr(args, "aero", "quasi-steady")
    return [Case(prop, op, args.blades, aero, settings) for op in ops]


def cmd_identify(args) -> int:
    from .identify import check_operating_points, identify
    from .io.files import check_writable
    from .io.hdf5 import write_transfer_matrix
    from .transfer_matrix import self_check_failures
    from .units import DEG_TO_RAD
    check_writable(args.output, _inputs(args))
    cases = _load_cases(args)
    if args.method is not None:
        cases = [replace(c, settings=replace(c.settings, method=args.method)) for c in cases]
    if args.check_isotropy:  # (the full method always measures it)
        cases = [replace(c, settings=replace(c.settings, isotropy_check=True)) for c in cases]
    from .model.trim import trim_rotor
    for warning in check_operating_points(cases):
        _err(f"tmflutter: warning: {warning}")
    trims = [trim_rotor(c) for c in cases]  # a target the rotor cannot reach is refused before anything else
    if not args.quiet:
        _err(f"identifying {cases[0].label} at {', '.join(f'{c.operating_point.airspeed_m_s:g}' for c in cases)} m/s")
    tm = identify(cases, jobs=args.jobs, progress=not args.quiet, trims=trims)
    write_transfer_matrix(args.output, tm)
    _err(f"trim: {cases[0].operating_point.trim_label}")
    for k in range(tm.n_operating_points):
        _err(f"V = {tm.airspeed_m_s[k]:7.4g} m/s: collective {tm.collective_rad[k] / DEG_TO_RAD:8.4f} deg, "
             f"thrust {tm.thrust_N[k]:9.4g} N, torque {tm.torque_Nm[k]:9.3g} N m | "
             f"linearity {100 * tm.linearity_error[k]:.3f} %, isotropy "
             + (f"{100 * tm.isotropy_error[k]:.3f} %" if math.isfinite(tm.isotropy_error[k])
                else "not measured (fast method; --check-isotropy measures it)"))
    _err(tm.derivatives().table())
    if "fast_fallback" in tm.settings:
        _err(f"tmflutter: note: {tm.settings['fast_fallback']}: a response tail of the fast method did not fit "
             "decaying modes there")
    _err(f"wrote {args.output}")
    failed = self_check_failures(tm)
    if failed:
        _err(f"tmflutter: warning: self-check failed: {'; '.join(failed)} (file written for inspection)")
        return 1
    return 0


def _analysable(path, what: str = "an analysis"):
    """A transfer-matrix file whose self-checks pass (one that failed them was written for
    inspection, not for ``what``)."""
    from .io.hdf5 import read_transfer_matrix
    from .transfer_matrix import self_check_failures
    tm = read_transfer_matrix(path)
    failed = self_check_failures(tm)
    if failed:
        raise InputError(f"{path} failed its self-checks ({failed[0]}{' …' if len(failed) > 1 else ''}): it is for "
                         f"inspection with 'tmflutter derivatives', not for {what}")
    return tm


def cmd_derivatives(args) -> int:
    from .conventions import finite_or_none
    from .derivatives import FIT_TOLERANCE, fit_error
    from .io.hdf5 import read_transfer_matrix
    from .transfer_matrix import self_check_failures
    if args.op is not None and not args.plot:
        raise InputError("--op selects the operating point of --plot; give --plot too")
    if args.plot:
        _check_plot_path(args.plot, args)
    tm = read_transfer_matrix(args.file)
    failed = self_check_failures(tm)
    f_max = tm.frequency_hz[-1]
    if args.band is not None and args.band > f_max:
        raise InputError(f"--band {args.band:g} Hz exceeds the highest identified frequency {f_max:g} Hz")
    d = tm.derivatives(args.band)
    op = args.op or 0
    if args.plot and not 0 <= op < tm.n_operating_points:
        raise InputError(f"--op {op} is out of range: the file holds {tm.n_operating_points} operating points")
    out = d.to_dict()
    miss = fit_error(tm, d)
    out.update({"propeller": tm.propeller, "variant": tm.variant, "blades": tm.blades, "aero_model": tm.aero_model,
                "checks": {"linearity_error": tm.linearity_error.tolist(),
                           "isotropy_error": [finite_or_none(v) for v in tm.isotropy_error], "fit_error": miss.tolist(),
                           "fit_tolerance": FIT_TOLERANCE}})
    _finish(args, out, (lambda: tm.plot(op=op)) if args.plot else None)
    if not args.json:
        _err(f"{tm.label}, fit band 0–{d.band_hz:g} Hz")
        _err(d.table())
    if np.any(miss > FIT_TOLERANCE):
        worst = int(np.argmax(miss))
        _err(f"tmflutter: warning: the linear fit H0 + iωH1 misses H by {100 * miss[worst]:.0f} % of the pitch–yaw block "
             f"over 0–{d.band_hz:g} Hz at V = {tm.airspeed_m_s[worst]:.4g} m/s (tolerance {100 * FIT_TOLERANCE:g} %): "
             "the derivatives summarize a frequency-dependent H only roughly; pylon and aircraft use the full H(iω)")
    if failed:  # the derivatives are shown (that is what inspection is for), the exit status says so
        _err(f"tmflutter: warning: {args.file} failed its self-checks: {'; '.join(failed)}")
        return 1
    return 0


def _collective(args, case) -> float:
    """--collective-deg, or the trim of the case's operating point (the propeller file's: windmilling
    unless it says otherwise; quasi-steady) [rad]."""
    from .model.trim import trim_rotor
    from .units import DEG_TO_RAD
    if args.collective_deg is not None:
        return args.collective_deg * DEG_TO_RAD
    return trim_rotor(case).collective_rad


def cmd_model(args) -> int:
    from .io.files import check_writable, write_text
    from .model.mjmodel import describe_model
    from .units import DEG_TO_RAD
    check_writable(args.mjcf, _inputs(args))
    case = _load_cases(args)[0]
    prop = case.propeller
    collective = _collective(args, case)
    desc = describe_model(prop, collective, args.blades, case.settings)
    write_text(args.mjcf, desc.mjcf)
    _err(f"wrote {args.mjcf} ({prop.name}/{prop.variant}/{args.blades}, collective "
         f"{collective / DEG_TO_RAD:.4f} deg); view it with: python -m mujoco.viewer --mjcf={args.mjcf}")
    return 0


def cmd_modes(args) -> int:
    from .model.blade_modes import blade_modes, campbell, modes_json
    from .inputs.case import check_blade_model
    from .model.flap import flap_modes
    from .units import DEG_TO_RAD, rad_s_to_rpm, rpm_to_rad_s
    if args.plot:
        _check_plot_path(args.plot, args)
    args.blades = "rigid"
    case = _load_cases(args)[0]
    prop, settings = case.propeller, case.settings
    flapping = prop.hub.flapping
    elastic = prop.blade.elastic is not None
    if not (elastic or flapping):
        check_blade_model(prop, "elastic")  # the one line that says what is missing
    collective = _collective(args, case)
    omega = case.operating_point.rotor_speed_rad_s
    still = blade_modes(prop, settings, 0.0, collective, args.n_modes) if elastic else []
    turning = blade_modes(prop, settings, omega, collective, args.n_modes) if elastic else []
    flap = flap_modes(prop, settings, omega, collective) if flapping else None
    diagram = None
    if args.plot:
        top = max(args.max_rpm or 1.5 * rad_s_to_rpm(omega), 1.0)
        speeds = rpm_to_rad_s(np.linspace(0.0, top, 25))
        diagram = campbell(prop, settings, speeds, collective, args.n_modes if elastic else 0,
                           operating_rotor_speed_rad_s=omega, progress=not args.quiet, flap=flapping)
    out = json.loads(modes_json(still, turning, rad_s_to_rpm(omega)))
    if flap is not None:
        out["rotating"].append({"label": "flap", "frequency_hz": flap.frequency_hz})
        out["flap"] = flap.to_dict()
    _finish(args, out, diagram.plot if diagram else None)
    if not args.json:
        if elastic:
            _err(f"{prop.name}/{prop.variant}: blade modes in vacuum, collective {collective / DEG_TO_RAD:.3f} deg")
            _err(f"{'mode':6s} {'0 rpm':>10s} {f'{rad_s_to_rpm(omega):.0f} rpm':>10s} {'damping':>9s}")
            by_label = {m.label: m for m in turning}
            for m in still:
                r = by_label.get(m.label)
                _err(f"{m.label:6s} {m.frequency_hz:8.2f} Hz {r.frequency_hz if r else float('nan'):8.2f} Hz "
                     f"{100 * m.damping_ratio:8.2f} %")
        if flap is not None:
            _err(f"{prop.name}/{prop.variant}: {flap.hub} hub, rigid blades, in vacuum at {rad_s_to_rpm(omega):.0f} rpm: "
                 f"flap ν_β = {flap.frequency_ratio:.4f} ({flap.frequency_hz:.3f} Hz rotating), ζ_β = "
                 f"{100 * flap.damping_ratio:.2f} %, coning {math.degrees(flap.coning_rad):.3f} deg; fixed frame: "
                 f"regressing {flap.fixed_frame_hz['regressing']:.3f} Hz, progressing "
                 f"{flap.fixed_frame_hz['progressing']:.3f} Hz")
    return 0


def cmd_pylon(args) -> int:
    from .analysis.pylon import find_f_stab, pylon_modes, relative_change, stability_map
    from .conventions import finite_or_none
    from .inputs.pylon import PylonModel
    if args.at and (args.plot or args.overlay or args.reference):
        raise InputError("--at gives the modes at one point; --plot, --overlay and --reference belong to the map")
    if args.overlay and not args.plot:
        raise InputError("--overlay draws on the map of --plot; give --plot too")
    if args.plot:
        _check_plot_path(args.plot, args)
    model = PylonModel.from_toml(args.model)
    tm = _analysable(args.file, "the pylon model")
    _check_op(args.op, tm, args.file)
    if args.at:
        f_pitch, f_yaw = args.at
        modes = pylon_modes(tm, model, np.array([f_pitch]), np.array([f_yaw]), args.op)
        out = modes.to_dict((0,))
        out.update({"f_pitch_hz": f_pitch, "f_yaw_hz": f_yaw, "airspeed_m_s": float(tm.airspeed_m_s[args.op])})
        if not all(m["converged"] for m in out["modes"]):
            raise InputError(f"the p-k iteration did not converge at f_pitch = {f_pitch:g} Hz, f_yaw = {f_yaw:g} Hz")
        if args.json:
            _print_json(out)
        else:
            _err(f"{tm.label} at {tm.airspeed_m_s[args.op]:.4g} m/s "
                 f"on the pylon at f_pitch = {f_pitch:g} Hz, f_yaw = {f_yaw:g} Hz"
                 + (" — STATIC DIVERGENCE" if out["static_divergence"] else ""))
            for m in out["modes"]:
                _err(f"  {m['label']:15s} {m['frequency_hz']:9.4f} Hz   damping ratio {m['damping_ratio']:+.5f}")
        return 0
    smap = stability_map(tm, model, args.op)
    out = smap.to_dict()
    out["airspeed_m_s"] = float(tm.airspeed_m_s[args.op])
    warnings = []
    if not math.isfinite(smap.f_stab_hz):
        warnings.append(f"{args.file} is stable on the whole diagonal {model.grid.f_min_hz:g}–{model.grid.f_max_hz:g} Hz "
                        "(ω_stab below the map's range, or none)")
    if args.reference:
        ref_tm = _analysable(args.reference, "the pylon model")
        _check_op(args.op, ref_tm, args.reference)
        ref = find_f_stab(ref_tm, model, args.op)
        out["reference_omega_stab_rad_s"] = finite_or_none(ref.omega_stab_rad_s)
        if math.isfinite(ref.f_stab_hz) and math.isfinite(smap.f_stab_hz):
            out["d_omega_stab"] = relative_change(smap.omega_stab_rad_s, ref.omega_stab_rad_s)
        else:
            out["d_omega_stab"] = None
            warnings.append(f"no Δω_stab: a vertex lies outside the map's range ({args.reference} or {args.file})")
    overlays = []
    for path in (args.overlay or ()) if args.plot else ():
        other = _analysable(path, "the pylon model")
        _check_op(args.op, other, path)
        overlays.append(stability_map(other, model, args.op))
    for warning in warnings:
        _err(f"tmflutter: warning: {warning}")
    _finish(args, out, (lambda: smap.plot(overlay=overlays)) if args.plot else None)
    if not args.json:
        if math.isfinite(smap.f_stab_hz):
            _err(f"{smap.label}: ω_stab = {smap.omega_stab_rad_s:.4f} rad/s (f_stab = {smap.f_stab_hz:.4f} Hz), "
                 f"critical mode: {smap.critical_whirl} whirl at {smap.critical_frequency_hz:.3f} Hz")
        if out.get("d_omega_stab") is not None:
            _err(f"Δω_stab against {args.reference}: {100 * out['d_omega_stab']:+.3f} %")
    return 0


def cmd_build_aircraft(args) -> int:
    from .analysis.aircraft.build import aircraft_propeller, build_aircraft
    from .inputs.propeller import load_propeller
    from .io.files import check_writable
    from .io.hdf5 import write_aircraft_model
    from .model.trim import rotor_properties
    check_writable(args.output, _inputs(args))
    prop, settings = load_propeller(args.propeller or aircraft_propeller(args.parameters))
    model = build_aircraft(args.parameters, rotor_properties(prop, settings), args.nacelle_stiffness_scale)
    write_aircraft_model(args.output, model)
    _err(f"{model.name}: {model.n_modes} modes ({int(np.sum(model.rigid))} rigid-body), "
         f"{len(model.k_red)} reduced frequencies up to {model.k_red[-1]:g}, hubs {', '.join(model.hub_names)}")
    for f, label in list(zip(model.frequency_hz, model.labels))[:16]:
        _err(f"  {f:8.3f} Hz  {label}")
    _err(f"wrote {args.output}")
    return 0


def cmd_import_model(args) -> int:
    from .analysis.aircraft.imported import import_modal_model
    from .inputs.modal_model import ModalModelSpec
    from .inputs.propeller import load_propeller
    from .io.files import check_readable, check_writable, read_text
    from .io.hdf5 import write_aircraft_model
    from .model.trim import rotor_properties
    spec_path = check_readable(args.model)
    spec = ModalModelSpec.from_toml(spec_path)
    check_writable(args.output, _inputs(args) + [spec.matrices_file, spec.shapes_file])
    prop, settings = load_propeller(args.propeller or spec.propeller)
    model = import_modal_model(spec, rotor_properties(prop, settings), read_text(spec_path))
    write_aircraft_model(args.output, model)
    coupled = "" if model.damping_matrix is None else ", a full damping matrix"
    _err(f"{model.name}: {model.n_modes} modes ({int(np.sum(model.rigid))} rigid-body{coupled}) from "
         f"{spec.matrices_file.name} ({spec.units}), {len(model.k_red)} reduced frequencies, hubs "
         f"{', '.join(model.hub_names)}, rotor {prop.name} ({spec.rotation or prop.rotation})")
    for f, label in list(zip(model.frequency_hz, model.labels))[:16]:
        _err(f"  {f:8.3f} Hz  {label}")
    _err(f"wrote {args.output}")
    return 0


def cmd_export_model(args) -> int:
    from .io.files import ensure_directory
    from .io.hdf5 import read_aircraft_model
    from .io.modal_export import export_modal_model
    model = read_aircraft_model(args.model)
    out = ensure_directory(args.output)
    paths = export_modal_model(model, out, args.name, binary=args.binary, units=args.units, n_modes=args.modes,
                               propeller=args.propeller or "g5")
    _err(f"wrote {', '.join(str(p) for p in paths)} ({args.units}, {'binary' if args.binary else 'ASCII'} OUTPUT4)")
    return 0


def cmd_export_nastran(args) -> int:
    from .conventions import angular_momentum
    from .io.files import check_writable
    from .io.nastran import propeller_bulk_data, write_bulk_data
    check_writable(args.output, _inputs(args))
    tm = _analysable(args.file, "the Nastran export")
    if len(tm.airspeed_m_s) > 99:
        raise InputError("the DMIG names KPk/BPk allow at most 99 airspeeds")
    d = tm.derivatives()
    h = (float(angular_momentum(tm.rotation, tm.polar_inertia_kg_m2, tm.rotor_speed_rad_s[0]))
         if args.gyroscopic else None)
    if args.gyroscopic and len(set(np.round(tm.rotor_speed_rad_s, 9))) > 1:
        raise InputError("--gyroscopic needs one rotor speed for all airspeeds of the file")
    lines = propeller_bulk_data(d.H0, d.H1, tm.airspeed_m_s, args.grid, args.coord, args.origin, np.eye(3), h, tm.label)
    write_bulk_data(args.output, lines)
    _err(f"{tm.label}: K2PP/B2PP pairs KP1/BP1 … KP{len(tm.airspeed_m_s)}/BP{len(tm.airspeed_m_s)} at grid "
         f"{args.grid} in CORD2R {args.coord} (fit 0–{d.band_hz:g} Hz); gyroscopic term "
         f"{'included' if h is not None else 'left to your model'}")
    _err(f"wrote {args.output}")
    return 0


def _grid_id(text: str) -> int:
    value = _positive_int(text)
    if value > 99_999_999:
        raise argparse.ArgumentTypeError(f"Nastran identification numbers have at most 8 digits, got {value}")
    return value


def _nacelle_scale(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and 0.0 < value <= 100.0):
        raise argparse.ArgumentTypeError(f"the nacelle stiffness scale must lie in (0, 100], got {text}")
    return value


def _number_list(check, what: str):
    """An argparse type: comma-separated numbers, each passed through ``check`` (one line if not)."""
    def parse(text: str) -> tuple:
        try:
            values = tuple(float(x) for x in text.split(",") if x.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a comma-separated list of numbers: {text!r}") from None
        for v in values:
            if not check(v):
                raise argparse.ArgumentTypeError(f"{what}, got {v:g}")
        return values
    return parse


def _pairs(text: str) -> tuple:
    """``A:B,C:D`` → ((A, B), (C, D)); the names are checked against Table 1 by the study."""
    pairs = []
    for item in (x.strip() for x in text.split(",") if x.strip()):
        parts = item.split(":")
        if len(parts) != 2 or not all(parts):
            raise argparse.ArgumentTypeError(f"{_quoted(item)} is not a pair NAME:NAME (e.g. sweep:GJ)")
        pairs.append((parts[0].strip(), parts[1].strip()))
    if not pairs:
        raise argparse.ArgumentTypeError("give at least one pair NAME:NAME")
    return tuple(pairs)


def _parameter_range(text: str) -> tuple:
    """``NAME=LOW,HIGH`` → (NAME, (LOW, HIGH)); width and name are checked by the study."""
    name, sep, values = text.partition("=")
    try:
        lo, hi = (float(x) for x in values.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{_quoted(text)} is not NAME=LOW,HIGH (e.g. sweep=0,0.1)") from None
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"{_quoted(text)} is not NAME=LOW,HIGH (e.g. sweep=0,0.1)")
    return name.strip(), (lo, hi)


def _name_list(text: str) -> tuple:
    names = tuple(x.strip() for x in text.split(",") if x.strip())
    if not names:
        raise argparse.ArgumentTypeError("give at least one parameter name")
    return names


def _count(low: int, high: int, what: str):
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be an integer, got {_quoted(text)}") from None
        if not low <= n <= high:
            raise argparse.ArgumentTypeError(f"{what} must lie in {low} … {high}, got {n}")
        return n
    return parse


def _speeds(text: str):
    try:
        start, stop, step = (float(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{_quoted(text)} is not START:STOP:STEP") from None
    if not (0 <= start < stop <= 1000.0 and step > 0 and (stop - start) / step <= 5000):
        raise argparse.ArgumentTypeError(f"{_quoted(text)}: need 0 ≤ START < STOP ≤ 1000 m/s, STEP > 0 and at most "
                                         "5000 speeds")
    return np.arange(start, stop + 0.5 * step, step)


def cmd_aircraft(args) -> int:
    from .analysis.aircraft.flutter import aircraft_flutter
    from .io.hdf5 import read_aircraft_model
    if args.plot:
        _check_plot_path(args.plot, args)
    if args.file is None and not args.no_propeller:
        raise InputError("give the transfer-matrix file of the propeller, or --no-propeller for the bare aircraft")
    model = read_aircraft_model(args.model)
    tm = None if args.no_propeller else _analysable(args.file, "the aircraft")
    if args.speeds is not None:
        speeds = args.speeds
    elif tm is not None:
        speeds = np.arange(tm.airspeed_m_s.min(), tm.airspeed_m_s.max() + 1e-9, 1.0)
    else:
        raise InputError("--no-propeller needs --speeds START:STOP:STEP")
    if args.f06:
        from .io.files import check_writable
        check_writable(args.f06, _inputs(args))
    result = aircraft_flutter(model, speeds, tm, allow_extrapolation=args.allow_extrapolation)
    for a, b, f_hz in result.sweep.shared_roots():
        _err(f"tmflutter: warning: modes '{a}' and '{b}' share one root at {f_hz:.4g} Hz in the sweep (the "
             "tracking lost one of them: its own root is not analysed)")
    clamped = int(result.sweep.clamped.sum())
    if clamped:
        _err(f"tmflutter: warning: {clamped} evaluations above the highest tabulated reduced frequency "
             f"{model.k_red[-1]:g} held its value (the highest modes at the lowest speeds)")
    if args.f06:
        from .io.nastran import write_flutter_summary
        density = float(tm.density_kg_m3[0]) if tm is not None else 1.225
        points = [{"label": label, "mach": model.mach, "density_ratio": density / 1.225,
                   "airspeed_m_s": result.sweep.airspeed_m_s, "p": result.sweep.p[:, j],
                   "reference_chord_m": model.reference_chord_m} for j, label in enumerate(result.sweep.labels)]
        write_flutter_summary(args.f06, points, f"{model.name} with {result.propeller or 'no propellers'}")
    _finish(args, result.to_dict(args.damping), (lambda: result.plot(damping=args.damping)) if args.plot else None)
    early = result.sweep.unstable_at_start()
    if early:
        _err(f"tmflutter: warning: {', '.join(early)} already unstable at the lowest airspeed {speeds[0]:g} m/s: "
             "its flutter speed lies at or below it (start the sweep lower)")
    if args.json:
        pass
    elif math.isfinite(result.V_F_m_s):
        whirl = ", ".join(f"{hub} {w or 'still'}" for hub, w in zip(model.hub_names, result.critical_whirl))
        _err(f"{model.name} with {result.propeller or 'no propellers'}: V_F = {result.V_F_m_s:.2f} m/s, "
             f"{result.flutter_frequency_hz:.3f} Hz, critical mode: {result.critical_label} (whirl: {whirl})")
    else:
        _err(f"{model.name} with {result.propeller or 'no propellers'}: no flutter onset between {speeds[0]:g} and "
             f"{speeds[-1]:g} m/s")
    return 1 if early else 0


def cmd_explain(args) -> int:
    """The flutter point's gradient with the derivatives, or a change against a reference split into
    the derivatives' shares (issue 18)."""
    from .analysis.explain import aircraft_gradient, check_comparable, derivatives_at, explanation, pylon_gradient
    from .io.hdf5 import read_aircraft_model
    from .inputs.pylon import PylonModel
    if args.plot:
        _check_plot_path(args.plot, args)
    what = "the pylon model" if args.model == "pylon" else "the aircraft"
    tm = _analysable(args.file, what)
    ref = _analysable(args.reference, what) if args.reference else None
    if args.model == "pylon":
        pylon = PylonModel.from_toml(args.pylon_model)
        for t, path in ((tm, args.file), (ref, args.reference)):
            if t is not None:
                _check_op(args.op, t, path)
        solve = lambda t: pylon_gradient(t, pylon, args.op)  # noqa: E731
        at = lambda t, g: derivatives_at(t, g.airspeed_m_s, args.op)  # noqa: E731
    else:
        aircraft = read_aircraft_model(args.aircraft_model)
        solve = lambda t: aircraft_gradient(aircraft, t)  # noqa: E731
        at = lambda t, g: derivatives_at(t, g.airspeed_m_s)  # noqa: E731
    if ref is not None:
        check_comparable(tm, ref, args.op if args.model == "pylon" else None)
    out = explanation(solve, at, tm, ref)
    _finish(args, out, (lambda: _plot_explain(out)) if args.plot else None)
    if not args.json:
        symbol, unit = ("ω_stab", "rad/s") if args.model == "pylon" else ("V_F", "m/s")
        _err(f"{tm.label} on {what}: {symbol} = {out['value']:.6g} {unit} (critical root {out['frequency_hz']:.4g} Hz, "
             f"derivatives at {out['airspeed_m_s']:.5g} m/s)")
        if ref is None:
            _err(f"{'derivative':<11}{'C':>14}{'∂/∂C [' + unit + ']':>18}")
            for n, g in sorted(out["gradient"].items(), key=lambda kv: -abs(kv[1] * out["derivatives"][kv[0]])):
                _err(f"{n:<11}{out['derivatives'][n]:14.6g}{g:18.6g}")
        else:
            _err(f"against {args.reference} ({symbol} = {out['reference_value']:.6g} {unit}): Δ{symbol} = "
                 f"{out['actual_change']:+.6g} {unit}, linear {out['linear_change']:+.6g}, residual {out['residual']:+.3g}")
            _err(f"{'derivative':<11}{'ΔC':>14}{'share [' + unit + ']':>16}")
            for n, c in sorted(out["contributions"].items(), key=lambda kv: -abs(kv[1]))[:8]:
                _err(f"{n:<11}{out['changes'][n]:14.6g}{c:16.6g}")
    return 0


def _plot_explain(out: dict):
    from .present.plots import plot_explain
    return plot_explain(out)


def cmd_sensitivity(args) -> int:
    from datetime import datetime, timezone
    from .io.files import ensure_directory
    from .study.definition import Study, StudyInputs
    from .study.report import write_outputs
    from .study.run import prepare, run_study
    from .transfer_matrix import LINEARITY_LIMIT
    if args.scheduler and args.jobs != 1:
        raise InputError("--jobs sets local processes; with --scheduler the cluster's workers run the tasks")
    screening = {"pairs": args.pairs, "parameters": args.parameters, "ranges": args.ranges, "levels": args.levels,
                 "trajectories": args.trajectories, "quick": args.quick or None,
                 "seed": args.seed}
    owners = {"pairs": ("interactions",), "parameters": ("morris",), "trajectories": ("morris",), "seed": ("morris",)}
    for name, value in screening.items():
        allowed = owners.get(name, ("interactions", "morris"))
        if value is not None and args.study not in allowed:
            raise InputError(f"--{name.rstrip('s') if name == 'ranges' else name} belongs to the "
                             f"{' and '.join(allowed)} stud{'ies' if len(allowed) > 1 else 'y'} (--study {allowed[0]})")
    grid = {"scales": args.nacelle_scales, "rpm_fractions": args.rpm_fractions, "offsets_deg": args.collective_offsets,
            "weakened": args.weakened_scale,
            "blades": args.blades if args.study not in ("interactions", "morris") else None}
    if args.study == "wingtip":
        from .study.definition import wingtip_configurations
        for name in ("variants", "pylon_model"):
            if getattr(args, name):
                raise InputError(f"the wingtip study has no --{name.replace('_', '-')} (its aircraft is built from "
                                 "--aircraft-model, a parameter file; no pylon)")
        inputs = StudyInputs.for_wingtip(args.propeller, args.aircraft_model)
        study = Study.named("wingtip", inputs.variants, args.aero)
        given = {k: v for k, v in grid.items() if v is not None}
        if given:
            from .study import definition as d
            defaults = {"scales": d.WINGTIP_NACELLE_SCALES, "rpm_fractions": d.WINGTIP_RPM_FRACTIONS,
                        "offsets_deg": d.WINGTIP_COLLECTIVE_OFFSETS_DEG, "weakened": d.WINGTIP_WEAKENED_SCALE,
                        "blades": "rigid"}
            study = replace(study, configurations=wingtip_configurations(**dict(defaults, **given)))
    else:
        if any(v is not None for v in grid.values()):
            raise InputError("--nacelle-scales, --rpm-fractions, --collective-offsets, --weakened-scale and --blades "
                             "belong to the wingtip study (--study wingtip; --blades also to interactions and morris)")
        inputs = StudyInputs.from_files(args.propeller, args.variants, args.pylon_model, args.aircraft_model)
        study = _screening_study(args, inputs) if args.study in ("interactions", "morris") else \
            Study.named(args.study, inputs.variants, args.aero)
    prop = inputs.propeller
    if args.method is not None:
        from .conventions import BLADE_MODELS
        study = replace(study, settings_overrides={b: dict(study.settings_overrides.get(b, {}), method=args.method)
                                                   for b in BLADE_MODELS})
    if args.trim is not None:
        from .inputs.propeller import parse_trim
        if study.kind in ("thrust", "wingtip"):
            raise InputError(f"the {study.kind} study sets its own trims: drop --trim")
        study = replace(study, trim=parse_trim(args.trim))
    study, inputs = prepare(study, inputs)
    out = ensure_directory(args.output)
    from .study.tasks import study_tasks
    n_id = len({t.key for tasks in study_tasks(study, inputs)[0].values() for t in tasks})  # shared ones run once
    aero = args.aero if study.kind != "thrust" else "unsteady and unsteady-inflow"
    _err(f"study {study.name}: {len(study.configurations)} configurations of {prop.name} ({aero}), "
         f"{n_id} identifications; cache in {out / 'cache'}")
    table = run_study(study, inputs, out, jobs=args.jobs, scheduler=args.scheduler, progress=not args.quiet)
    st = table.statistics
    context = {"propeller": f"{prop.name} ({args.propeller or 'shipped'})",
               "created_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
               "airspeeds": ", ".join(f"{op.airspeed_m_s:.4g}" for op in study.operating_points(prop))}
    if study.kind == "flap":
        return _flap_outputs(args, table, inputs, out, context)
    if study.kind == "thrust":
        return _thrust_outputs(args, table, out, context)
    if study.kind == "wingtip":
        context["aircraft"] = inputs.aircraft_parameters.stem
        return _wingtip_outputs(args, table, out, context)
    if study.kind == "interactions":
        return _interaction_outputs(args, table, out, context)
    if study.kind == "morris":
        return _morris_outputs(args, table, out, context)
    from .study.explain import decomposition_lines
    context["decomposition"] = decomposition_lines(table, inputs, out / "transfer_matrices")
    paths = write_outputs(table, out, context)
    _err(f"{st['identifications_computed']} identifications computed, {st['identifications_reused']} reused; "
         f"{st['evaluations_computed']} evaluations computed, {st['evaluations_reused']} reused; "
         f"{st['wall_s']:.1f} s ({st['workers']})")
    for r in table.rows:
        res = r.result
        if math.isfinite(res.V_F_m_s):
            flutter = f"V_F {res.V_F_m_s:8.2f} m/s ({r.dV_F_m_s:+7.2f} m/s)"
        else:
            flutter = f"V_F > {res.V_max_m_s:.1f} m/s (no flutter in range)"
        _err(f"  {res.variant:16s} {res.blades:8s} ω_stab {res.omega_stab_rad_s:8.4f} rad/s "
             f"({100 * r.d_omega_stab:+7.3f} %)   {flutter}")
    _err(f"wrote {', '.join(str(p) for p in paths)}")
    if args.json:
        _print_json(table.to_dict())
    status = 0
    bad = [r.configuration.name for r in table.rows if r.result.linearity_error > LINEARITY_LIMIT]
    if bad:
        _err(f"tmflutter: warning: linearity self-check failed for {', '.join(bad)} (see report.md)")
        status = 1
    if table.failures:
        name, why = next(iter(table.failures.items()))
        more = f" and {len(table.failures) - 1} more" if len(table.failures) > 1 else ""
        _err(f"tmflutter: warning: no result for {name}: {why}{more} (listed in report.md)")
        status = 1
    return status


def _screening_study(args, inputs):
    """The interactions or morris study the options describe."""
    ranges = {}
    for name, bounds in args.ranges or ():
        if name in ranges:
            raise InputError(f"--range {name} is given twice")
        ranges[name] = bounds
    blades = args.blades or "elastic"
    if args.study == "interactions":
        from .study.interactions import interactions_study
        return interactions_study(inputs, args.pairs, args.levels or 3, blades, args.aero, args.quick, ranges)
    from .study.screening import morris_study
    return morris_study(inputs, args.parameters, args.trajectories, args.levels or 4, args.seed or 0, blades,
                        args.aero, args.quick, ranges)


def _interaction_outputs(args, table, out, context) -> int:
    """The interaction study's files and summary: CSV, maps, report."""
    from .study.interactions import write_interaction_outputs
    paths = write_interaction_outputs(table, out, context)
    lines = []
    for a, b in table.plan.pairs:
        w, v = (table.non_additivity((a, b), q) for q in ("d_omega_stab", "dV_F_m_s"))
        shown = [f"{name} {100 * x:.1f} %" if math.isfinite(x) else f"{name} —" for name, x in (("ω_stab", w), ("V_F", v))]
        lines.append(f"  {a} × {b}: largest interaction / largest change: {', '.join(shown)}")
    return _study_summary(args, table, paths, lines)


def _morris_outputs(args, table, out, context) -> int:
    """The Morris study's files and summary: the ranking of each output."""
    from .study.screening import OUTPUTS, Screening, write_morris_outputs
    paths = write_morris_outputs(table, out, context)
    lines = []
    for key, (_, _, label) in OUTPUTS.items():
        scr = table.effects.get(key)
        if isinstance(scr, Screening):
            top = ", ".join(f"{scr.names[i]} {scr.mu_star[i]:.3g}" for i in np.argsort(-scr.mu_star)[:5])
            flagged = table.flagged.get(key)
            lines.append(f"  {label}: μ* {top}" + (f"; interacting or nonlinear: {', '.join(flagged)}" if flagged else ""))
        else:
            lines.append(f"  {label}: not computed — {scr}")
    return _study_summary(args, table, paths, lines)


def _thrust_outputs(args, table, out, context) -> int:
    """The thrust study's files and summary: CSV, charts, report."""
    from .study.thrust import write_thrust_outputs
    paths = write_thrust_outputs(table, out, context)
    lines = []
    for r in table.rows:
        v = r.values()
        w = "—" if v["omega_stab_rad_s"] is None else f"{v['omega_stab_rad_s']:.3f}"
        f = "—" if v["V_F_m_s"] is None else f"{v['V_F_m_s']:.2f}"
        lines.append(f"  {v['aero']:16s} {v['blades']:8s} thrust {v['thrust_N']:9.1f} N  ω_stab {w} rad/s  V_F {f} m/s")
    return _study_summary(args, table, paths, lines)


def _wingtip_outputs(args, table, out, context) -> int:
    """The wingtip study's files and summary: CSV, V-g / V-f charts, report."""
    from .study.wingtip import write_wingtip_outputs
    paths = write_wingtip_outputs(table, out, context)
    lines = []
    for r in table.rows:
        v = r.values()
        what = (f"pitch {v['collective_offset_deg']:+g}°" if v["trim"] == "collective" else "windmilling")
        bound = "≤ " if v["unstable_from_start"] else ""
        f = "no flutter" if v["V_F_m_s"] is None else f"V_F {bound}{v['V_F_m_s']:.1f} m/s ({v['critical_mode']})"
        z = "—" if v["engine_damping_ratio_at_110_m_s"] is None else f"{v['engine_damping_ratio_at_110_m_s']:.4f}"
        lines.append(f"  mounts {100 * v['nacelle_stiffness_scale']:5g} %  rpm {100 * v['rpm_fraction']:4g} %  "
                     f"{what:13s} {f}; engine modes' least ζ at 110 m/s {z}")
    return _study_summary(args, table, paths, lines)


def _study_summary(args, table, paths, lines=()) -> int:
    """The end of a flap or thrust study: tallies, the rows' lines, the files, JSON, failures."""
    st = table.statistics
    _err(f"{st['identifications_computed']} identifications computed, {st['identifications_reused']} reused; "
         f"{st['evaluations_computed']} evaluations computed, {st['evaluations_reused']} reused; "
         f"{st['wall_s']:.1f} s ({st['workers']})")
    for line in lines:
        _err(line)
    _err(f"wrote {', '.join(str(p) for p in paths)}")
    if args.json:
        _print_json(table.to_dict())
    if table.failures:
        name, why = next(iter(table.failures.items()))
        more = f" and {len(table.failures) - 1} more" if len(table.failures) > 1 else ""
        _err(f"tmflutter: warning: no result for {name}: {why}{more} (listed in report.md)")
        return 1
    return 0


def _flap_outputs(args, table, inputs, out, context) -> int:
    """The flap study's files and summary: CSV, charts, a few stability maps, report."""
    from .analysis.pylon import stability_map
    from .io.hdf5 import read_transfer_matrix
    from .study.flap import MAP_CASES, write_flap_outputs
    done = {r.hub: r for r in table.rows}
    maps = {}
    for setting in MAP_CASES:
        if setting in done:
            name = f"{setting.name}-rigid"
            maps[setting.name] = stability_map(read_transfer_matrix(out / "transfer_matrices" / f"{name}.h5"),
                                               inputs.pylon)
    return _study_summary(args, table, write_flap_outputs(table, out, context, maps))


def cmd_timedomain(args) -> int:
    from .analysis.pylon import pylon_modes
    from .conventions import finite_or_none
    from .identify import identify
    from .inputs.pylon import PylonModel
    from .units import rad_s_to_rpm
    from .validation.timedomain import TransientSettings, time_domain_modes, validation_sweep
    if args.sweep is None and (args.f_pitch is None or args.f_yaw is None):
        raise InputError("give --f-pitch and --f-yaw, or --sweep F_MIN F_MAX N for the validation sweep")
    if args.sweep is not None and (args.f_pitch is not None or args.f_yaw is not None):
        raise InputError("--sweep runs the diagonal f_pitch = f_yaw itself; leave out --f-pitch and --f-yaw")
    if args.sweep is not None:
        f_min, f_max, n = args.sweep
        if not (0.0 < f_min < f_max <= 1000.0 and 2 <= n <= 200 and n == int(n)):
            raise InputError("--sweep needs 0 < F_MIN < F_MAX ≤ 1000 Hz and an integer 2 ≤ N ≤ 200 points")
    if args.plot:
        _check_plot_path(args.plot, args)
    if args.airspeed and len(args.airspeed) > 1:
        raise InputError("timedomain runs one operating point: give one --airspeed")
    case = _load_cases(args)[0]
    prop, op = case.propeller, case.operating_point
    pylon = PylonModel.from_toml(args.model)
    transient = TransientSettings(duration_s=args.duration)
    if args.transfer_matrix:
        tm = _analysable(args.transfer_matrix, "the time-domain comparison")
        wanted = (prop.name, prop.variant, args.blades, args.aero, op.trim_label)
        target = tm.trim_target[0]
        found = (tm.propeller, tm.variant, tm.blades, tm.aero_model,
                 replace(op, trim=tm.trim, trim_target=None if math.isnan(target) else float(target)).trim_label)
        point = (tm.airspeed_m_s[0], tm.rotor_speed_rad_s[0], tm.density_kg_m3[0])
        same_point = all(math.isclose(a, b, rel_tol=1e-9)
                         for a, b in zip(point, (op.airspeed_m_s, op.rotor_speed_rad_s, op.density_kg_m3)))
        if found != wanted or not same_point:
            raise InputError(f"{args.transfer_matrix} holds {'/'.join(found)} at {point[0]:.4g} m/s, "
                             f"{rad_s_to_rpm(point[1]):.5g} rpm, {point[2]:.4g} kg/m^3, not {'/'.join(wanted)} at "
                             f"{op.airspeed_m_s:.4g} m/s, {rad_s_to_rpm(op.rotor_speed_rad_s):.5g} rpm, "
                             f"{op.density_kg_m3:.4g} kg/m^3")
    else:
        _err(f"identifying H of {case.label} at {op.airspeed_m_s:g} m/s "
             "for the TM prediction")
        tm = identify(case, jobs=args.jobs, progress=not args.quiet)
    if args.sweep is not None:
        sweep = validation_sweep(case, pylon, tm, np.linspace(f_min, f_max, int(n)), transient,
                                 progress=not args.quiet)
        out = {"f_hz": sweep.f_hz.tolist(), "time_domain_damping_ratio": sweep.time_domain.tolist(),
               "tm_damping_ratio": sweep.tm.tolist(), "time_domain_frequency_hz": sweep.time_domain_frequency_hz.tolist(),
               "tm_frequency_hz": sweep.tm_frequency_hz.tolist(),
               "omega_stab_tm_rad_s": finite_or_none(sweep.omega_stab_tm_rad_s),
               "omega_stab_time_domain_rad_s": finite_or_none(sweep.omega_stab_time_domain_rad_s)}
        _finish(args, out, sweep.plot if args.plot else None)
        if not args.json:
            _err(f"{sweep.label}: least damping ratio on the diagonal")
            _err(f"{'f [Hz]':>8s} {'time domain':>12s} {'TM':>10s}")
            for f, a, b in zip(sweep.f_hz, sweep.time_domain.min(axis=1), sweep.tm.min(axis=1)):
                _err(f"{f:8.3f} {a:+12.5f} {b:+10.5f}")
            _err(f"ω_stab: TM {sweep.omega_stab_tm_rad_s:.3f} rad/s, time domain "
                 f"{sweep.omega_stab_time_domain_rad_s:.3f} rad/s")
        return 0
    modes = time_domain_modes(case, pylon, args.f_pitch, args.f_yaw, transient)
    prediction = pylon_modes(tm, pylon, np.array([args.f_pitch]), np.array([args.f_yaw]), 0).to_dict((0,))
    out = modes.to_dict()
    out["tm_prediction"] = prediction
    _finish(args, out, modes.plot if args.plot else None)
    if not args.json:
        _err(f"{modes.transient.label} on the pylon at f_pitch = {args.f_pitch:g} Hz, f_yaw = {args.f_yaw:g} Hz "
             f"(fit residual {modes.fit.residual:.1e})")
        _err(f"  {'mode':16s} {'time domain':>22s} {'TM (pylon --at)':>24s}")
        for m, p in zip(out["modes"], prediction["modes"]):
            _err(f"  {m['label']:16s} {m['frequency_hz']:8.4f} Hz ζ {m['damping_ratio']:+.5f}   "
                 f"{p['frequency_hz']:8.4f} Hz ζ {p['damping_ratio']:+.5f} ({p['label']})")
    return 0


def _check_op(op: int, tm, path) -> None:
    if not 0 <= op < tm.n_operating_points:
        raise InputError(f"--op {op} is out of range: {path} holds {tm.n_operating_points} operating points")


def _save_plot(axes, path: str) -> None:
    from .io.files import save_figure
    save_figure(axes, path)
    _err(f"wrote {path}")


def _check_plot_path(path: str, args) -> None:
    from .io.files import check_writable
    check_writable(path, _inputs(args))
    if Path(path).suffix.lower() not in (".png", ".pdf", ".svg") or str(path).endswith(("/", "\\")):
        raise InputError(f"plot file {path} must end in .png, .pdf or .svg")


def _support_frequency(text: str) -> float:
    value = _positive_float(text)
    if value < 1e-3:
        raise argparse.ArgumentTypeError(f"{_quoted(text)} Hz is not a nacelle support frequency (at least 0.001 Hz)")
    if value > 1000.0:
        raise argparse.ArgumentTypeError(f"{_quoted(text)} Hz is not a nacelle support frequency (at most 1000 Hz)")
    return value


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{_quoted(text)} is not a number") from None


def _collective_deg(text: str) -> float:
    value = _number(text)
    if not -90.0 <= value <= 90.0:
        raise argparse.ArgumentTypeError(f"{_quoted(text)} must be an angle between -90 and 90 degrees")
    return value


def _positive_float(text: str) -> float:
    value = _number(text)
    if not (value > 0.0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{_quoted(text)} must be positive and finite")
    return value


def _quoted(text: str) -> str:
    """An argument for an error line, cut to 40 characters."""
    return repr(text) if len(text) <= 40 else repr(text[:37] + "...")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:  # not an integer, or more digits than Python converts
        raise argparse.ArgumentTypeError(f"{_quoted(text)} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{_quoted(text)} must be at least 1")
    return value


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _jobs(text: str) -> int:
    """Worker processes: at least 1, at most one per CPU of this machine (more only share the
    cores and multiply the memory)."""
    value = _positive_int(text)
    if value > _cpu_count():
        raise argparse.ArgumentTypeError(f"{value} worker processes exceed the {_cpu_count()} CPUs of this machine")
    return value


def _mode_count(text: str) -> int:
    value = _positive_int(text)
    if value > 100:
        raise argparse.ArgumentTypeError(f"{value} modes: at most 100 (the blade's hinge chain has fewer)")
    return value


def _add_configuration(p: argparse.ArgumentParser, speeds: bool = True, blades: bool = True) -> None:
    p.add_argument("propeller", help="propeller TOML file, or a shipped propeller by name (g5)")
    p.add_argument("--variant", default="nominal", help="blade-parameter variant (default: nominal)")
    p.add_argument("--variants", help="variants TOML file (default: variants.toml beside the propeller file)")
    if blades:
        p.add_argument("--blades", choices=("rigid", "elastic"), default="rigid", help="blade model (default: rigid)")
    p.add_argument("--rpm", type=_positive_float, help="rotor speed [rpm] (default: the propeller's reference)")
    p.add_argument("--density", type=_positive_float, help="air density [kg/m^3] (default: the reference)")
    if speeds:
        p.add_argument("--airspeed", type=_positive_float, nargs="+", action="extend", metavar="V",
                       help="airspeed(s) [m/s]; repeat or list several (default: the reference)")


def _add_aero(p: argparse.ArgumentParser) -> None:
    from .conventions import AERO_MODELS
    p.add_argument("--aero", choices=AERO_MODELS, default="unsteady",
                   help="blade aerodynamics: unsteady-inflow adds induced inflow (BEM + Pitt–Peters) (default: unsteady)")


def _add_method(p: argparse.ArgumentParser) -> None:
    p.add_argument("--method", choices=("full", "fast"), help="identification method: full (six DOFs, two "
                   "amplitudes, the file's record; the reference) or fast (four DOFs and the rotor's isotropy, "
                   "short records with a fitted modal tail) (default: the propeller file's, fast)")


def _add_trim(p: argparse.ArgumentParser) -> None:
    p.add_argument("--trim", metavar="KIND[:TARGET]", help="windmilling, collective:DEG, thrust:N or power:W "
                   "(shaft power, positive driving the rotor) (default: the propeller file's operating point)")


class _Parser(argparse.ArgumentParser):
    """Argument errors as one line, like every other error."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="tmflutter", description=__doc__.split("\n")[0])
    parser.add_argument("--version", action="version", version=f"tmflutter {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("identify", help="trim and identify the hub transfer matrix H(iω) into an HDF5 file")
    _add_configuration(p)
    _add_aero(p)
    _add_trim(p)
    p.add_argument("--timestep", type=_positive_float, help="simulation time step [s] (default: from the file)")
    _add_method(p)
    p.add_argument("--check-isotropy", action="store_true", help="fast method: pulse z and ψ too and measure the "
                   "isotropy error (H still takes those columns from the isotropy; the full method always measures it)")
    p.add_argument("--jobs", type=_jobs, default=1, help="worker processes for the pulse runs")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("-o", "--output", required=True, help="output HDF5 file")
    p.set_defaults(func=cmd_identify)

    p = sub.add_parser("derivatives", help="propeller derivatives of an identified H")
    p.add_argument("file", help="transfer-matrix HDF5 file")
    p.add_argument("--band", type=_positive_float, help="fit band 0..BAND [Hz] (default: as identified)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.add_argument("--plot", help="Bode plot of the main H entries with the linear fit (PNG/PDF/SVG)")
    p.add_argument("--op", type=int, help="operating point index for --plot (default 0)")
    p.set_defaults(func=cmd_derivatives)

    p = sub.add_parser("pylon", help="stability map and ω_stab of the simplified 2-DOF pylon model")
    p.add_argument("file", help="transfer-matrix HDF5 file")
    p.add_argument("--model", help="pylon TOML file or shipped name (default: pylon, SPEC §6.1)")
    p.add_argument("--plot", help="stability map (PNG/PDF/SVG)")
    p.add_argument("--overlay", nargs="+", metavar="H.h5", help="further transfer-matrix files drawn on the map")
    p.add_argument("--reference", metavar="H.h5", help="reference file for Δω_stab")
    p.add_argument("--at", nargs=2, type=_support_frequency, metavar=("F_PITCH", "F_YAW"),
                   help="eigenvalues at one support point [Hz]")
    p.add_argument("--op", type=int, default=0, help="operating point of the file (default 0)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.set_defaults(func=cmd_pylon)

    p = sub.add_parser("explain", help="why ω_stab or V_F is what it is: its gradient with the propeller derivatives, "
                       "or a change against a reference split into the derivatives' shares")
    p.add_argument("file", help="transfer-matrix HDF5 file (the aircraft: at several airspeeds)")
    p.add_argument("--reference", metavar="NOMINAL.h5", help="decompose the change against this file")
    p.add_argument("--model", choices=("pylon", "aircraft"), default="pylon",
                   help="the pylon's vertex ω_stab or the aircraft's flutter speed V_F (default: pylon)")
    p.add_argument("--pylon-model", help="pylon TOML file or shipped name (default: pylon)")
    p.add_argument("--aircraft-model", help="aircraft model file or shipped name (default: generic_turboprop)")
    p.add_argument("--op", type=int, default=0, help="operating point of the file for the pylon (default 0)")
    p.add_argument("--plot", help="bar chart of the shares or of the gradient (PNG/PDF/SVG)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.set_defaults(func=cmd_explain)

    p = sub.add_parser("aircraft", help="p-k flutter sweep of the generic twin turboprop with the propeller")
    p.add_argument("file", nargs="?", help="transfer-matrix HDF5 file (at several airspeeds)")
    p.add_argument("--model", help="aircraft model file or shipped name (default: generic_turboprop)")
    p.add_argument("--speeds", type=_speeds, help="START:STOP:STEP [m/s] (default: the identified range, 1 m/s)")
    p.add_argument("--no-propeller", action="store_true", help="the bare aircraft")
    p.add_argument("--allow-extrapolation", action="store_true",
                   help="allow airspeeds outside the identified range (H extrapolated)")
    p.add_argument("--plot", help="V-g and V-f diagrams (PNG/PDF/SVG)")
    p.add_argument("--damping", choices=("zeta", "g"), default="zeta",
                   help="damping of the V-g plot and the JSON: zeta = −Re p/|p| (positive stable, default) or "
                   "Nastran's g = 2 Re p/Im p (positive unstable)")
    p.add_argument("--f06", metavar="FILE", help="write the flutter summary in Nastran's f06 layout (g, one block "
                   "per mode)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.set_defaults(func=cmd_aircraft)

    p = sub.add_parser("build-aircraft", help="build the aircraft model file from its parameter file")
    p.add_argument("parameters", help="aircraft parameter TOML, or a shipped one by name (generic_turboprop)")
    p.add_argument("--propeller", help="propeller whose rotor mass the hubs carry (file or shipped name; default: the "
                   "parameter file's [aircraft] propeller, else g5)")
    p.add_argument("--nacelle-stiffness-scale", type=_nacelle_scale, default=1.0, metavar="S",
                   help="factor on both engine mount springs (default 1)")
    p.add_argument("-o", "--output", required=True, help="output HDF5 file")
    p.set_defaults(func=cmd_build_aircraft)

    p = sub.add_parser("import-model", help="an aircraft model file from your modal model (Nastran OUTPUT4 matrices "
                       "named in a small TOML file, SPEC §12)")
    p.add_argument("model", help="the import TOML file (names the OUTPUT4 files beside it)")
    p.add_argument("--propeller", help="propeller whose spin the hubs carry (default: the file's [rotor] propeller)")
    p.add_argument("-o", "--output", required=True, help="output aircraft model HDF5 file")
    p.set_defaults(func=cmd_import_model)

    p = sub.add_parser("export-model", help="an aircraft model as OUTPUT4 matrices and the TOML that imports them")
    p.add_argument("model", help="aircraft model file or shipped name")
    p.add_argument("--name", default="model", help="base name of the .op4 and .toml files (default model)")
    p.add_argument("--binary", action="store_true", help="binary OUTPUT4 (default ASCII)")
    p.add_argument("--units", choices=("SI", "mm-t-s", "in-slinch-s"), default="SI", help="unit system (default SI)")
    p.add_argument("--modes", type=_positive_int, help="keep the first N modes")
    p.add_argument("--propeller", help="the propeller the TOML names for the hubs' spin (default g5)")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory")
    p.set_defaults(func=cmd_export_model)

    p = sub.add_parser("export-nastran", help="the propeller as Nastran DMIG stiffness and damping matrices at a hub "
                       "grid, one pair per airspeed, with the hub frame as CORD2R")
    p.add_argument("file", help="transfer-matrix HDF5 file")
    p.add_argument("--grid", type=_grid_id, required=True, metavar="ID", help="the hub grid of your model")
    p.add_argument("--coord", type=_grid_id, required=True, metavar="ID", help="the CORD2R id of the hub frame")
    p.add_argument("--origin", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "Z"),
                   help="the hub in the basic system (its axes are the basic ones: x forward, y right, z down)")
    p.add_argument("--gyroscopic", action="store_true",
                   help="add the spinning rotor's gyroscopic coupling to every B2PP (default: left to your model)")
    p.add_argument("-o", "--output", required=True, help="output bulk data file (.bdf)")
    p.set_defaults(func=cmd_export_nastran)

    p = sub.add_parser("sensitivity", help="the blade-parameter sensitivity study: Δω_stab, ΔV_F and derivative changes")
    p.add_argument("--study", choices=("paper", "quick", "flap", "thrust", "wingtip", "interactions", "morris"),
                   default="paper",
                   help="paper: every variant (SPEC §5); quick: a few at coarse settings; flap: G5 on flapping hubs, "
                   "pylon only; thrust: windmilling to 1 MW shaft power, with and without inflow; wingtip: X3 on the "
                   "semi-span wing, mounts weakened, rpm and blade pitch as mitigation; interactions: two-parameter "
                   "maps; morris: a Morris screening of the Table-1 parameters, Sobol indices of a surface fitted to "
                   "it where they interact (default: paper)")
    p.add_argument("--propeller", help="propeller TOML file or shipped name (default: g5)")
    p.add_argument("--variants", help="variants TOML file (default: variants.toml beside the propeller file)")
    _add_aero(p)
    _add_trim(p)
    _add_method(p)
    p.add_argument("--pylon-model", help="pylon TOML file or shipped name (default: pylon)")
    p.add_argument("--aircraft-model", help="aircraft model file or shipped name (default: generic_turboprop; the "
                   "wingtip study: a parameter file, default wingtip_semispan.toml)")
    p.add_argument("--nacelle-scales", type=_number_list(lambda v: math.isfinite(v) and 0.0 < v <= 100.0,
                                                          "a nacelle stiffness scale must lie in (0, 100]"),
                   metavar="S,S,...", help="wingtip study: mount stiffness scales at the full rpm (default "
                   "1,0.18,0.15,0.12,0.05)")
    p.add_argument("--rpm-fractions", type=_number_list(lambda v: math.isfinite(v) and 0.0 < v <= 1.5,
                                                         "an rpm fraction must lie in (0, 1.5]"),
                   metavar="F,F,...", help="wingtip study: rpm fractions at the weakened mount, windmilling (default "
                   "1,0.9,0.81,0.75,0.66,0.5)")
    p.add_argument("--collective-offsets", type=_number_list(lambda v: math.isfinite(v) and abs(v) <= 45.0,
                                                              "a collective offset must lie within ±45°"),
                   metavar="DEG,...", help="wingtip study: blade pitch above the windmilling one at 110 m/s, held "
                   "(collective trim), at the weakened mount (default -4,0,4,8,12)")
    p.add_argument("--weakened-scale", type=_nacelle_scale, metavar="S",
                   help="wingtip study: the weakened mount of the rpm and pitch rows (default 0.05)")
    p.add_argument("--blades", choices=("rigid", "elastic"),
                   help="wingtip study: the blade model of every row (default rigid); interactions and morris: the "
                   "blades whose parameters vary (default elastic)")
    p.add_argument("--pairs", type=_pairs, metavar="A:B,...",
                   help="interactions: the Table-1 parameters mapped together (default sweep:GJ,CL0:EI_oop,CLa:sweep; "
                   "rigid blades CLa:sweep,CL0:CMa)")
    p.add_argument("--parameters", type=_name_list, metavar="NAME,...",
                   help="morris: the Table-1 parameters screened (default: all of the blade model)")
    p.add_argument("--range", type=_parameter_range, action="append", metavar="NAME=LOW,HIGH", dest="ranges",
                   help="interactions and morris: a parameter's range instead of the variants file's ± changes "
                   "(repeatable)")
    p.add_argument("--levels", type=_count(2, 10, "--levels"), metavar="N",
                   help="interactions: values per parameter on each map (default 3, the nominal added where it is not "
                   "one); morris: grid levels (even, default 4)")
    p.add_argument("--trajectories", type=_count(2, 10000, "--trajectories"), metavar="R",
                   help="morris: one-at-a-time paths, r (k + 1) runs (default 4; --quick 2)")
    p.add_argument("--seed", type=_count(0, 2**31 - 1, "--seed"), help="morris: the design's seed (default 0)")
    p.add_argument("--quick", action="store_true",
                   help="interactions and morris: the quick study's coarse identification of rigid blades and (morris) "
                   "two trajectories")
    p.add_argument("--jobs", type=_jobs, default=1, help="worker processes on this machine")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the tasks on a Dask distributed cluster "
                   "(e.g. tcp://host:8786) instead of local processes")
    p.add_argument("--json", action="store_true", help="print the results as JSON on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory (holds the cache too)")
    p.set_defaults(func=cmd_sensitivity)

    p = sub.add_parser("timedomain", help="direct time simulation of the propeller on the pylon: whirl modes "
                       "from the transient next to the TM prediction")
    _add_configuration(p)
    _add_aero(p)
    _add_trim(p)
    p.add_argument("--f-pitch", type=_support_frequency, metavar="HZ", help="pitch support frequency [Hz]")
    p.add_argument("--f-yaw", type=_support_frequency, metavar="HZ", help="yaw support frequency [Hz]")
    p.add_argument("--sweep", nargs=3, type=_positive_float, metavar=("F_MIN", "F_MAX", "N"),
                   help="validation sweep on the diagonal f_pitch = f_yaw with the time-domain ω_stab")
    p.add_argument("--model", help="pylon TOML file or shipped name (default: pylon)")
    p.add_argument("--transfer-matrix", metavar="H.h5", help="identified H of the same configuration for the TM "
                   "prediction (default: identify it now)")
    p.add_argument("--duration", type=_positive_float, default=4.0, help="simulated time [s] (default 4)")
    p.add_argument("--jobs", type=_jobs, default=1, help="worker processes for the identification")
    p.add_argument("--plot", help="transient with the fitted modes, or the sweep's damping plot (PNG/PDF/SVG)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_timedomain)

    p = sub.add_parser("modes", help="natural frequencies of the elastic blade, non-rotating and rotating")
    _add_configuration(p, speeds=False, blades=False)
    p.add_argument("--collective-deg", type=_collective_deg, help="collective pitch [deg] (default: windmilling trim)")
    p.add_argument("--n-modes", type=_mode_count, default=6, help="number of modes (default 6)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.add_argument("--plot", help="Campbell diagram of blade frequencies against rpm (PNG/PDF/SVG)")
    p.add_argument("--max-rpm", type=_positive_float, help="upper end of the Campbell diagram [rpm]")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("model", help="write the MuJoCo model (MJCF) of a propeller for the viewer")
    _add_configuration(p, speeds=False)
    p.add_argument("--collective-deg", type=_collective_deg, help="collective pitch [deg] (default: windmilling trim)")
    p.add_argument("--mjcf", required=True, help="output MJCF file")
    p.set_defaults(func=cmd_model)
    return parser


def main(argv=None) -> int:
    import matplotlib
    matplotlib.use("Agg")  # the command line draws into files only
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # an argument error (one line on stderr, exit 2), --help or --version (0)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        return args.func(args)
    except TmflutterError as exc:
        if args.debug:
            raise
        print(f"tmflutter: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("tmflutter: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # a path the file system refuses (too long, no permission, …), or a full disk
        if args.debug:
            raise
        name = str(exc.filename or "")
        name = name if len(name) <= 60 else name[:57] + "..."
        print(f"tmflutter: error: cannot use {name or 'a file'}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # an error the code did not foresee: still one line by default
        if args.debug:
            raise
        print(f"tmflutter: internal error: {type(exc).__name__}: {exc} (run with --debug for the traceback)",
              file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
