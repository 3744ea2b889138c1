"""DLR's Loads Kernel as an independent p-k solver (a test-only dependency)."""


def loads_kernel_pk(M, D, K, k_red, Q_hh, c_ref, rho, speeds):
    """Loads Kernel's PKMethodRodden (Nastran's p-k formulation) driven on the given matrices."""
    from loadskernel.equations.mona_frequency_domain import PKMethodRodden
    from loadskernel.interpolate import MatrixInterpolation

    class Driven(PKMethodRodden):
        def __init__(self):  # noqa: D401 - no Loads Kernel model: the matrices are given
            self.Mhh, self.Dhh, self.Khh = M, D, K
            self.macgrid = {"c_ref": c_ref}
            self.atmo = {"rho": rho}
            self.aero = {"k_red": k_red}
            self.simcase = {"flutter_para": {"method": "pk_rodden", "tracking": "MAC*PCC", "Vtas": speeds}}

        def setup_frequence_parameters(self):
            self.n_modes = M.shape[0]
            self.states = [f"q{i}" for i in range(2 * self.n_modes)]
            self.Vvec = speeds

        def build_AIC_interpolators(self):
            self.Qhh_interp = MatrixInterpolation(k_red, Q_hh)

    return Driven().eval_equations()


def write_two_dof_wing_model(path, mach=0.3):
    """A small Loads Kernel model file in its documented layout, written by Loads Kernel's own
    ``dump_hdf5``: a rigid rectangular wing (4 m × 1 m, 8 × 4 doublet-lattice panels from panelaero)
    on a plunge and a pitch spring about its 35 % chord — generalized coordinates plunge z [m] and
    pitch θ_y [rad] with a non-unit, coupled mass (centre of gravity 10 % of the chord behind the
    axis), the aerogrid's Nmat, Rmat, Amat, the unsteady AICs Qjj at k_red 0 … 2, and one structural
    grid at the axis (ID 7) for a hub.  Axes x aft, y right, z up."""
    import numpy as np
    import scipy.sparse as sp
    from loadskernel.io_functions.data_handling import dump_hdf5
    from tmflutter.analysis.aircraft.dlm import Surface, aerogrid, qjj

    c, span, x_ea = 1.0, 4.0, 0.35
    surface = Surface("wing", (0.0, 0.0, 0.0), (0.0, span, 0.0), c, c, 8, 4, ())
    grid = aerogrid([surface])
    n = grid["n"]
    k_red = np.concatenate([[0.0], np.linspace(0.02, 2.0, 45)])
    Qjj = qjj(grid, mach, k_red, c)
    m, r_gyr, x_cg = 200.0, 0.25 * c, 0.10 * c
    I_ea = m * (r_gyr**2 + x_cg**2)
    Mhh = np.array([[m, -m * x_cg], [-m * x_cg, I_ea]])
    Khh = np.diag([m * (2 * np.pi * 2.0) ** 2, I_ea * (2 * np.pi * 5.0) ** 2])
    Dhh = 0.02 * Khh / (2 * np.pi * 3.0)

    def modes_at(points):
        phi = np.zeros((6 * len(points), 2))
        for i, P in enumerate(points):
            phi[6 * i + 2, 0] = 1.0                  # plunge
            phi[6 * i + 2, 1] = -(P[0] - x_ea)       # pitch nose-up: the leading edge rises
            phi[6 * i + 4, 1] = 1.0
        return phi

    Nmat = sp.lil_matrix((n, 6 * n))
    Rmat = sp.lil_matrix((6 * n, 6 * n))
    for j in range(n):
        Nmat[j, 6 * j:6 * j + 3] = grid["N"][j]
        Rmat[6 * j + 1, 6 * j + 5] = -1.0
        Rmat[6 * j + 2, 6 * j + 4] = 1.0
    hub = np.array([[x_ea, 0.5 * span, 0.0]])
    model = {
        "mass": {"M1": {"Mhh": Mhh, "Khh": Khh, "Dhh": Dhh, "PHIjh": modes_at(grid["offset_j"]),
                        "PHIlh": modes_at(grid["offset_l"]), "PHIkh": modes_at(grid["offset_k"]),
                        "PHIh_strc": modes_at(hub).T, "n_modes": 2}},
        "aero": {"A1": {"Qjj_unsteady": Qjj, "k_red": k_red}},
        "aerogrid": {"Nmat": Nmat.tocsc(), "Rmat": Rmat.tocsc(), "Amat": sp.diags(grid["A"], format="csc"),
                     "n": n, "N": grid["N"], "A": grid["A"]},
        "macgrid": {"c_ref": c},
        "strcgrid": {"ID": np.array([7]), "set": np.arange(6).reshape(1, 6), "n": 1, "offset": hub},
        "atmo": {"sea_level": {"rho": 1.225}},
    }
    dump_hdf5(str(path), model)


def loads_kernel_pk_of_file(path, rho, speeds, mass="M1", aero="A1"):
    """Loads Kernel's PKMethodRodden on a model file, its matrices read and its Qhh assembled by
    Loads Kernel itself (``load_hdf5_dict``, ``Common.setup_aero_matrices``,
    ``PKMethodRodden.build_AIC_interpolators``); the k_red = 0 table entry is left out, as its p-k
    divides by k_red."""
    from types import SimpleNamespace

    import numpy as np
    from loadskernel.equations.common import Common
    from loadskernel.equations.mona_frequency_domain import PKMethodRodden
    from loadskernel.io_functions.data_handling import load_hdf5, load_hdf5_dict

    class FromFile(PKMethodRodden):
        def __init__(self):  # noqa: D401 - only what the p-k needs
            model = load_hdf5(str(path))
            self.mass = load_hdf5_dict(model["mass"][mass])
            self.aero = load_hdf5_dict(model["aero"][aero])
            self.aerogrid = load_hdf5_dict(model["aerogrid"])
            self.macgrid = load_hdf5_dict(model["macgrid"])
            positive = self.aero["k_red"] > 0.0
            self.aero["k_red"] = self.aero["k_red"][positive]
            self.aero["Qjj_unsteady"] = self.aero["Qjj_unsteady"][positive]
            self.Mhh, self.Khh, self.Dhh = self.mass["Mhh"], self.mass["Khh"], self.mass["Dhh"]
            self.PHIjh, self.PHIlh = self.mass["PHIjh"], self.mass["PHIlh"]
            self.PHIjf = self.PHIjh
            self.jcl = SimpleNamespace(aero={"method": "mona_freq_dom"})
            Common.setup_aero_matrices(self)
            self.atmo = {"rho": rho}
            self.simcase = {"flutter_para": {"method": "pk_rodden", "tracking": "MAC*PCC", "Vtas": speeds}}

        def setup_frequence_parameters(self):
            self.n_modes = self.Mhh.shape[0]
            self.states = [f"q{i}" for i in range(2 * self.n_modes)]
            self.Vvec = speeds

    return FromFile().eval_equations()
