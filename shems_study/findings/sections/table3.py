"""Table 3 of the default scenario beside the paper's, in its layout."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..config import LAW_LABELS
from ..format import fixed, table


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The table, the paper's two bases of its decreases and how far apart the absolute values are."""
    t3 = numbers["table3"]
    paper = t3["paper"]
    lines = [
        "## Table 3, default scenario",
        "",
        "Decrease (%) = (Table 1 - Table 2) / Table 1 x 100; against passive (passive - law) / passive x 100; "
        "positive = lower = better.",
        "",
    ]
    head = [
        "Change control law",
        "a_wb (m/s^2)",
        "a_wphi (rad/s^2)",
        "a_wtheta (rad/s^2)",
        "paper a_wb",
        "paper a_wphi",
        "paper a_wtheta",
    ]
    lines += table(
        head,
        [
            [LAW_LABELS["fuzzy3"], *(fixed(v, 4) for v in t3["fuzzy3"]), *(fixed(v, 4) for v in paper["table1"])],
            [LAW_LABELS["fuzzy9"], *(fixed(v, 4) for v in t3["fuzzy9"]), *(fixed(v, 4) for v in paper["table2"])],
            [
                "Decrease (%)",
                *(fixed(v, 2) for v in t3["decrease_t2_vs_t1"]),
                *(fixed(v, 2) for v in paper["decrease"]),
            ],
            [LAW_LABELS["passive"], *(fixed(v, 4) for v in t3["passive"]), "-", "-", "-"],
            ["Decrease vs passive, Table 1 (%)", *(fixed(v, 2) for v in t3["decrease_t1_vs_passive"]), "-", "-", "-"],
            ["Decrease vs passive, Table 2 (%)", *(fixed(v, 2) for v in t3["decrease_t2_vs_passive"]), "-", "-", "-"],
        ],
    )
    return lines + [
        "",
        "The paper's printed decreases are (Table 1 - Table 2) / Table 2 of its own values "
        f"({', '.join(fixed(v, 2) for v in paper['decrease_over_table2'])} %); on the Table 1 basis it defines "
        f"they are {', '.join(fixed(v, 2) for v in paper['decrease_over_table1'])} %. Our Table 1 figures are "
        + ", ".join(f"{ratio:.2f}" for ratio in t3["table1_over_paper"])
        + " times the paper's (a_wb, a_wphi, a_wtheta): the vehicle data are our assumptions, so absolute values "
        "are not comparable, only the signs and sizes of the decreases.",
        "",
        "![decreases against the paper](decrease_vs_paper.png)",
    ]
