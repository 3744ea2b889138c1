"""A study kind written the way docs/development.md#adding-a-study-kind says — one module, one
registry entry — for the test that the machinery needs nothing else: the nominal rigid G5 at one
airspeed factor (its own option ``--toy-factor``), coarse settings, the pylon's ω_stab in a table."""

from __future__ import annotations

from dataclasses import dataclass

from tmflutter.inputs import arguments
from tmflutter.study.definition import Configuration, Study, StudyInputs
from tmflutter.study.evaluate import standard_evaluation
from tmflutter.study.kind import Option, StudyRequest, variant_cases, with_request_settings
from tmflutter.study.outputs import ReportParts, fmt

COLUMNS = ("configuration", "airspeed_factor", "omega_stab_rad_s", "critical_whirl")


@dataclass(frozen=True)
class ToyTable:
    study: Study
    rows: tuple  # (configuration name, ConfigurationResult)
    failures: dict
    statistics: dict

    json_name = "toy.json"

    def values(self) -> list[dict]:
        return [{"configuration": name, "airspeed_factor": self.study.reference_factor,
                 "omega_stab_rad_s": r.omega_stab_rad_s, "critical_whirl": r.critical_whirl} for name, r in self.rows]

    def csv_tables(self) -> dict:
        return {"toy.csv": (COLUMNS, self.values())}

    def to_dict(self) -> dict:
        return {"study": self.study.name, "rows": self.values(), "failures": self.failures}

    def results(self) -> dict:
        return dict(self.rows)

    def charts(self, out_dir) -> list:
        return []

    def report(self, context: dict, out_dir) -> ReportParts:
        lines = ["| configuration | ω_stab [rad/s] |", "|---|---:|"]
        lines += [f"| {name} | {fmt(r.omega_stab_rad_s, '.4f')} |" for name, r in self.rows]
        return ReportParts("Toy study", ("One configuration at one airspeed.",), tuple(lines))

    def summary_lines(self) -> list[str]:
        return [f"  {name}: ω_stab {r.omega_stab_rad_s:.4f} rad/s" for name, r in self.rows]


class ToyKind:
    name = "toy"
    summary = "the nominal rigid G5 at one airspeed (a test's kind)"
    options = (Option("--toy-factor", "the airspeed as a multiple of the reference (default 1)",
                      arguments.positive_float, "F"),)

    def make(self, request: StudyRequest) -> tuple[Study, StudyInputs]:
        inputs = StudyInputs.from_files(request.propeller, request.variants, request.pylon_model,
                                        request.aircraft_model)
        factor = request.option("toy_factor", 1.0)
        study = Study("toy", (Configuration("nominal", "rigid"),), request.aero_model, airspeed_factors=(factor,),
                      reference_factor=factor, aircraft=False, settings_overrides={"rigid": {"record_s": 0.5,
                                                                                              "df_hz": 0.5}},
                      kind="toy")
        return with_request_settings(study, request), inputs

    def prepare(self, study: Study, inputs: StudyInputs) -> Study:
        return study

    def cases(self, study: Study, propeller, settings, config: Configuration) -> list:
        return variant_cases(study, propeller, settings, config)

    def evaluation(self, study: Study, inputs: StudyInputs, config: Configuration, tm):
        return standard_evaluation(study, inputs, tm)

    def table(self, study: Study, inputs: StudyInputs, results: dict, failures: dict, statistics: dict):
        return ToyTable(study, tuple((c.name, results[c]) for c in study.configurations if c in results), failures,
                        statistics)


KIND = ToyKind()
