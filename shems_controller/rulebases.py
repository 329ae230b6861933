"""The paper's rule bases as data (section III). Rows are the relative velocity zdot_n, columns the
relative displacement z_n, as printed."""

from __future__ import annotations

from .fuzzy import RuleBase, make_rulebase

#: Table 1, the reference SHEMs law: inputs N, Z, P; output S, M, L centred at 0, 0.5, 1 on [0, 1].
FUZZY3: RuleBase = make_rulebase(
    "fuzzy3",
    input_labels=("N", "Z", "P"),
    output_labels=("S", "M", "L"),
    output_range=(0.0, 1.0),
    table=(
        # z:  N    Z    P
        ("S", "M", "L"),  # zdot N
        ("M", "M", "M"),  # zdot Z
        ("L", "M", "S"),  # zdot P
    ),
)

_NINE = ("NVB", "NB", "NM", "NS", "ZE", "PS", "PM", "PB", "PVB")

#: Table 2, the improved law: nine sets on [-1, 1] for inputs and output.
FUZZY9: RuleBase = make_rulebase(
    "fuzzy9",
    input_labels=_NINE,
    output_labels=_NINE,
    output_range=(-1.0, 1.0),
    table=(
        # z:   NVB    NB     NM     NS     ZE    PS     PM     PB     PVB
        ("ZE", "PVB", "PM", "PS", "ZE", "NS", "NS", "NM", "NM"),  # zdot NVB
        ("NM", "ZE", "PB", "PS", "ZE", "NS", "NM", "NM", "NM"),  # zdot NB
        ("NVB", "NB", "ZE", "PM", "ZE", "NM", "NM", "NM", "NB"),  # zdot NM
        ("NVB", "NVB", "NVB", "ZE", "ZE", "NM", "NB", "NB", "NB"),  # zdot NS
        ("NVB", "NVB", "NVB", "NVB", "ZE", "NVB", "NVB", "NVB", "NVB"),  # zdot ZE
        ("NB", "NB", "NB", "NM", "ZE", "ZE", "NVB", "NVB", "NVB"),  # zdot PS
        ("NB", "NM", "NM", "NM", "ZE", "PM", "ZE", "NB", "NVB"),  # zdot PM
        ("NM", "NM", "NM", "NS", "ZE", "PS", "PB", "ZE", "NM"),  # zdot PB
        ("NM", "NM", "NS", "NS", "ZE", "PS", "PM", "NVB", "ZE"),  # zdot PVB
    ),
)

RULEBASES: dict[str, RuleBase] = {FUZZY3.name: FUZZY3, FUZZY9.name: FUZZY9}
