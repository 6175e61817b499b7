"""``calibrated``: the ``viscous`` model (Bernoulli plus Poiseuille loss, no recovery) whose
jet-area ratio (the paper's separation ratio) is a fitted function of the Reynolds number
Re = |Phi| / (w nu):

    A_jet / A0 = s(Re) = s_inf + c / sqrt(Re),

the laminar boundary layer's Re^-1/2 scaling. s_inf and c are least-squares fits to the CFD of
the envelope's constrictions (``snakemake calibration``): at each CFD point the ratio with
which ``viscous`` reproduces the CFD's flow rate at the CFD's pressure drop. The fit, its data
and its residual are in ``calibration.yaml`` beside this module (README, "Flow models").

Where s >= 1 the jet separates where the area reaches s A0, as in the paper. Where s < 1 (the
CFD's flow is below even a jet of the throat's area with Poiseuille loss: entrance losses and
a jet narrower than the throat) the jet leaves at the throat with the contracted area s A0, a
vena contracta: p falls by Bernoulli and Poiseuille to the throat and to p2 after it.

Since s depends on the flow rate it sets, Phi is the fixed point of Phi -> viscous(s(Re(Phi))).
Outside the fitted Reynolds range s is held at the range's end with a warning: below it the
viscous loss dominates and the ratio matters less and less; above ``far_factor`` times the
range's top the model refuses (InputError).
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from reduced_model.errors import InputError
from reduced_model.flow.base import FlowSettings, Jet, fixed_ratio_exit
from reduced_model.flow.viscous import jet_with_loss

CALIBRATION_FILE = Path(__file__).with_name("calibration.yaml")
#: A floor under the fitted ratio (a jet of a fifth of the throat), never reached in the data.
LOWEST_RATIO = 0.2


class CalibrationRangeWarning(UserWarning):
    """The calibrated model was used outside the Reynolds range of its data."""


@dataclass(frozen=True)
class Calibration:
    s_inf: float
    c: float
    reynolds_min: float
    reynolds_max: float
    far_factor: float = 10.0

    def ratio(self, reynolds: float) -> float:
        """s(Re), Re held within the fitted range (warning when it had to be)."""
        if reynolds > self.far_factor * self.reynolds_max:
            raise InputError(
                f"flow model 'calibrated': Re = {reynolds:.4g} is far outside its data "
                f"(Re {self.reynolds_min:g}-{self.reynolds_max:g}; refused above "
                f"{self.far_factor:g} x {self.reynolds_max:g}); use flow.model 'viscous' or "
                "'paper', or extend the calibration (snakemake calibration)")
        held = min(max(reynolds, self.reynolds_min), self.reynolds_max)
        if held != reynolds and reynolds > 0:
            warnings.warn(CalibrationRangeWarning(
                f"flow model 'calibrated' used at Re = {reynolds:.4g}, outside its data "
                f"(Re {self.reynolds_min:g}-{self.reynolds_max:g}); its separation ratio is "
                f"held at the value of Re = {held:g}"), stacklevel=3)
        return max(LOWEST_RATIO, self.s_inf + self.c / np.sqrt(held))


@functools.lru_cache(maxsize=4)
def load_calibration(path: Path = CALIBRATION_FILE) -> Calibration:
    """The fit in ``path`` (written by ``snakemake calibration``)."""
    if not Path(path).is_file():
        raise InputError(f"flow model 'calibrated': no calibration file {path}; make it with "
                         "`snakemake calibration`")
    raw = yaml.safe_load(Path(path).read_text())
    fit = raw["fit"]
    return Calibration(s_inf=float(fit["s_inf"]), c=float(fit["c"]),
                       reynolds_min=float(raw["reynolds_range"][0]),
                       reynolds_max=float(raw["reynolds_range"][1]),
                       far_factor=float(raw.get("far_factor", 10.0)))


def jet_at_ratio(x: np.ndarray, area: np.ndarray, dp_pa: float, settings: FlowSettings,
                 ratio: float) -> Jet:
    """``viscous`` at the separation ratio ``ratio``."""
    x_sep, x_jet, a_jet = fixed_ratio_exit(x, area, ratio)
    return jet_with_loss(x, area, dp_pa, settings, x_sep, x_jet, a_jet, "calibrated")


def jet(x: np.ndarray, area: np.ndarray, dp_pa: float, settings: FlowSettings,
        calibration: Calibration | None = None) -> Jet:
    calibration = calibration or load_calibration()
    scale = settings.depth_m * settings.kinematic_viscosity_m2_s
    ratio = calibration.ratio(calibration.reynolds_max)
    for _ in range(100):
        answer = jet_at_ratio(x, area, dp_pa, settings, ratio)
        new_ratio = calibration.ratio(answer.flow_m3s / scale)
        if abs(new_ratio - ratio) <= 1e-12 * ratio:
            break
        ratio = new_ratio
    return answer
