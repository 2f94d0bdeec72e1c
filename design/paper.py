"""The paper's numbers, in one place, each with where the paper gives it.

Moon & Kim, "Active and passive suppressions of nonlinear panel flutter using finite element
method" (AIAA J., 2001): a simply supported square [45/-45/90/0]s graphite/epoxy panel,
0.3 x 0.3 x 0.001 m, with PZT (PSI-5A4E) patches 0.5 mm thick bonded on the bottom side.

Every value is a :class:`PaperValue` (the number, its unit, the figure/table/section of the
paper that gives it and a note on how we read it). The report compares our results with
:data:`CASE_VALUES`; the SIL suite's passive criterion for the heated cases comes from
:data:`PASSIVE_REDUCTION_PERCENT`. This module is data only: it imports nothing.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "CASE_VALUES",
    "F11_HZ",
    "L1_DUAL",
    "L2_DUAL",
    "LAMBDA_CR",
    "L_SINGLE",
    "MU_OVER_MACH",
    "PANEL_VALUES",
    "PASSIVE_REDUCTION_PERCENT",
    "PASSIVE_REDUCTION_T20",
    "PASSIVE_REDUCTION_T30",
    "R1_DUAL",
    "R2_DUAL",
    "RESPONSE_POINT",
    "R_FIRST_SWEEP",
    "R_SINGLE",
    "T0_CR_SINE",
    "PaperValue",
]


@dataclass(frozen=True)
class PaperValue:
    """One number quoted by the paper.

    ``key`` names the quantity (stable, used to find our matching number), ``value`` is in
    ``unit`` (SI except %; the paper's temperatures are amplitudes, so its °C are K here, the
    tool's one temperature unit), ``source`` is the figure, table or section of the paper,
    ``note`` how we read it (e.g. an OCR slip).
    """

    key: str
    quantity: str
    value: float
    unit: str
    source: str
    note: str = ""


_R_NOTE = "printed as kΩ in the OCR text, read as Ω"

# --- The panel (Sec. VI, Numerical Results) ------------------------------------------------
LAMBDA_CR = PaperValue("lambda_cr", "λcr, flutter boundary", 205.0, "", "Sec. VI (text)",
                       "paper: bare panel; ours: full model with the patches bonded (short circuit)")
T0_CR_SINE = PaperValue("T0_cr_sine", "T0,cr, sine-temperature buckling", 19.07, "K", "Sec. VI (text)",
                        "ours: with the patches; the paper's 19.07 °C is an amplitude, the same in K")
F11_HZ = PaperValue("f11_hz", "f(1,1), first natural frequency", 64.07, "Hz", "Sec. VI (text), patch of Fig. 3",
                    "ours: with the patches, short circuit, unheated")
MU_OVER_MACH = PaperValue("mu_over_mach", "aerodynamic damping μ/M", 0.01, "", "Sec. VI (text)")
RESPONSE_POINT = (0.75, 0.5)
"""Where the paper plots w/h: (x/a, y/b) (Sec. VI)."""

# --- One shunt, mode (1,1) (Figs. 5-7, 10) -------------------------------------------------
R_FIRST_SWEEP = PaperValue("shunt_R_first_sweep", "shunt R of the first L sweep", 3899.0, "Ω", "Fig. 5")
L_SINGLE = PaperValue("shunt_L_11", "shunt L, mode (1,1)", 25.0, "H", "Figs. 5, 6 and 10")
R_SINGLE = PaperValue("shunt_R_11", "shunt R, mode (1,1)", 2800.0, "Ω", "Figs. 6, 7 and 10")

# --- Two shunts, modes (1,1) and (2,1) (Figs. 13, 15 and 17) -------------------------------
L1_DUAL = PaperValue("shunt_L_11", "shunt L1, mode (1,1)", 27.49, "H", "Figs. 13, 15 and 17")
L2_DUAL = PaperValue("shunt_L_21", "shunt L2, mode (2,1)", 4.93, "H", "Figs. 13, 15 and 17")
R1_DUAL = PaperValue("shunt_R_11", "shunt R1, mode (1,1)", 1653.0, "Ω", "Figs. 13, 15 and 17", _R_NOTE)
R2_DUAL = PaperValue("shunt_R_21", "shunt R2, mode (2,1)", 787.0, "Ω", "Figs. 13, 15 and 17", _R_NOTE)

# --- Passive suppression of the heated panel, λ = 250 (Figs. 15 and 17) --------------------
PASSIVE_REDUCTION_T20 = PaperValue("passive_reduction_percent", "passive peak reduction, T0 = 20 K",
                                   60.0, "%", "Fig. 15 and its text ('about 60 %')")
PASSIVE_REDUCTION_T30 = PaperValue("passive_reduction_percent", "passive peak reduction, T0 = 30 K",
                                   30.0, "%", "Fig. 17 and its text ('about 30 %')")

PANEL_VALUES = (LAMBDA_CR, T0_CR_SINE, F11_HZ)
"""The panel's numbers, quoted for every built-in paper case."""

CASE_VALUES: dict[str, tuple[PaperValue, ...]] = {
    "paper-single": PANEL_VALUES + (L_SINGLE, R_SINGLE),
    "paper-dual": PANEL_VALUES + (L1_DUAL, L2_DUAL, R1_DUAL, R2_DUAL),
    "paper-thermal-20": PANEL_VALUES + (PASSIVE_REDUCTION_T20,),
    "paper-thermal-30": PANEL_VALUES + (PASSIVE_REDUCTION_T30,),
}
"""The paper's numbers for each built-in case (by case name)."""

PASSIVE_REDUCTION_PERCENT: dict[str, float] = {
    "paper-thermal-20": PASSIVE_REDUCTION_T20.value,
    "paper-thermal-30": PASSIVE_REDUCTION_T30.value,
}
"""Peak reductions the paper claims for its shunts on the heated panel (Figs. 15, 17), percent."""

STAND_IN_PATCHES: dict[str, str] = {
    "paper-single": (
        "The paper's Fig. 3 (the patch) is missing from the OCR, so the patch is a stand-in. Its two "
        "constraints cannot both be met by one 0.5 mm patch in this model: f(1,1) = 64.07 Hz needs a small "
        "patch (about 0.0036 m^2 centred: 63.4 Hz, but its closed-form (1,1) tuning is 65 H and no R-L value "
        "adds damping at λ = 290), the closed-form 25 H a large one (about 0.011 m^2, which stiffens the panel "
        "so that nothing flutters at 290). One shunt adds only 0.01-0.02 of damping to the coalescence flutter "
        "mode here, so it removes a limit cycle robustly (R ±5 %, L ±5 %, C_p ±10 %) only within about 1 % of "
        "the patched panel's own flutter boundary: the stand-in (0.0875 × 0.1 m next to the centre) was chosen "
        "so that λ = 290 lies in that window (λ / λcr,damped about 1.01). The case file lists the layouts tried."
    ),
}
"""Why a built-in case's stand-in patch layout was chosen where the paper's figure is missing."""
