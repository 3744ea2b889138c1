"""The reduced grids of the study kinds that the tests run (tests/study/conftest.py runs each once)."""

FAST = {"rigid": {"record_s": 0.5, "df_hz": 0.5}}
WINGTIP_GRID = ["--nacelle-scales", "1,0.05", "--rpm-fractions", "0.75", "--collective-offsets", "0",
                "--weakened-scale", "0.05"]
MAPS = ["--study", "interactions", "--blades", "rigid", "--pairs", "CMa:sweep", "--levels", "2", "--quick"]
MORRIS = ["--study", "morris", "--blades", "rigid", "--quick", "--parameters", "CMa,sweep", "--trajectories", "2"]


def flap_hubs():
    """Three hubs of the flap study: the articulated rotor's lowest ν_β, a precone, a gimbal with δ3."""
    from tmflutter.study.kinds.flap import HubSetting
    return (HubSetting("articulated", 0.12, None, 0.0), HubSetting("articulated", 0.12, 1.2, 0.05, precone_deg=5.0),
            HubSetting("gimbal", 0.0, 1.3, 0.1, delta3_deg=15.0))


def thrust_configurations():
    """400 kW with induced inflow, and windmilling without."""
    from tmflutter.study.definition import Configuration
    from tmflutter.study.kinds.thrust import ThrustPoint
    return (Configuration("nominal", "rigid", ThrustPoint("unsteady-inflow", ("power", 400e3))),
            Configuration("nominal", "rigid", ThrustPoint("unsteady", ("windmilling", None))))
