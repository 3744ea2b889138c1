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
