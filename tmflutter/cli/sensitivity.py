"""``tmflutter sensitivity``: run a study of one of the registered kinds — the blade-parameter
sensitivity study and its relatives (docs/studies.md) — into a directory that holds its cache, its
transfer matrices and its report (docs/cli.md#tmflutter-sensitivity)."""

from __future__ import annotations

from ..errors import InputError
from ..inputs import arguments
from .common import add_aero, add_method, add_trim, err, json_text, warn

NAME = "sensitivity"


def add_parser(sub) -> None:
    from ..study.registry import KINDS
    p = sub.add_parser(NAME, help="the blade-parameter sensitivity study: Δω_stab, ΔV_F and derivative changes")
    p.add_argument("--study", choices=tuple(KINDS), default="paper",
                   help="; ".join(f"{k.name}: {k.summary}" for k in KINDS.values()) + " (default: paper)")
    p.add_argument("--propeller", help="propeller TOML file or shipped name (default: g5)")
    p.add_argument("--variants", help="variants TOML file (default: variants.toml beside the propeller file)")
    add_aero(p)
    add_trim(p)
    add_method(p)
    p.add_argument("--pylon-model", help="pylon TOML file or shipped name (default: pylon)")
    p.add_argument("--aircraft-model", help="aircraft model file or shipped name (default: generic_turboprop; the "
                   "wingtip study: a parameter file, default wingtip_semispan.toml)")
    for flag, owners in kind_options(KINDS).items():
        option = owners[0][1]
        helps: dict = {}  # the same help for several kinds once
        for kind, o in owners:
            helps.setdefault(o.help, []).append(kind)
        help = "; ".join(f"{' and '.join(kinds)}: {text}" for text, kinds in helps.items())
        if option.action == "store_true":
            p.add_argument(flag, action="store_true", default=None, dest=option.name, help=help)
        else:
            p.add_argument(flag, type=option.type, metavar=option.metavar, choices=option.choices,
                           action=option.action, dest=option.name, help=help)
    p.add_argument("--jobs", type=arguments.jobs, default=1, help="worker processes on this machine")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the tasks on a Dask distributed cluster "
                   "(e.g. tcp://host:8786) instead of local processes")
    p.add_argument("--json", action="store_true", help="print the results as JSON on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory (holds the cache too)")


def kind_options(kinds: dict) -> dict:
    """Each study option's flag → the (kind name, Option) pairs of the kinds that take it."""
    out: dict = {}
    for kind in kinds.values():
        for option in kind.options:
            out.setdefault(option.flag, []).append((kind.name, option))
    return out


def run(args) -> int:
    from ..io.files import ensure_directory
    from ..study.outputs import context_of, run_tally, warnings, write_outputs
    from ..study.registry import kind_named
    from ..study.run import plan_study, run_plan
    from ..study.runners import check_scheduler
    if args.scheduler is not None and args.jobs != 1:
        raise InputError("--jobs sets local processes; with --scheduler the cluster's workers run the tasks")
    kind = kind_named(args.study)
    study, inputs = kind.make(request_of(args, kind))
    plan = plan_study(study, inputs)
    if args.scheduler is not None:  # every option checked before the directory is made
        check_scheduler(args.scheduler)
    out = ensure_directory(args.output)
    aero = " and ".join(dict.fromkeys(t.case.aero_model for tasks in plan.tasks.values() for t in tasks))
    err(f"study {plan.study.name}: {len(plan.study.configurations)} configurations of {inputs.propeller.name} "
        f"({aero or args.aero}), {plan.n_identifications} identifications; cache in {out / 'cache'}")
    table = run_plan(plan, out, jobs=args.jobs, scheduler=args.scheduler, progress=not args.quiet)
    label = f"{inputs.propeller.name} ({args.propeller or 'shipped'})"
    paths = write_outputs(table, out, context_of(plan.study, plan.inputs, label))
    err(run_tally(table.statistics), *table.summary_lines(), f"wrote {', '.join(str(p) for p in paths)}")
    if args.json:
        print(json_text(table.to_dict()))
    problems = warnings(table)
    warn(*problems)
    return 1 if problems else 0


def request_of(args, kind):
    """The study request of the command line: the common options, and the kind's own — an option
    of another kind refused, naming the kinds that take it."""
    from ..inputs.propeller import parse_trim
    from ..study.kind import StudyRequest
    from ..study.registry import KINDS
    mine = {option.flag for option in kind.options}
    for flag, owners in kind_options(KINDS).items():
        if flag not in mine and getattr(args, owners[0][1].name) is not None:
            names = [name for name, _ in owners]
            listed = " and ".join([", ".join(names[:-1]), names[-1]] if len(names) > 1 else names)
            raise InputError(f"{flag} belongs to the {listed} stud{'ies' if len(names) > 1 else 'y'} "
                             f"(--study {names[0]})")
    return StudyRequest(args.propeller, args.variants, args.pylon_model, args.aircraft_model, args.aero,
                        parse_trim(args.trim) if args.trim is not None else None, args.method,
                        {option.name: getattr(args, option.name) for option in kind.options})
