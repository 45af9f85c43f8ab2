"""The paper's own words behind each claim of SPEC §5, and how the report tests it.

The sentences are quoted from the results section of Nguyen & Oudeyer (2012); the statistics are ours
(docs/decisions/reproduction.md, "How the claims are tested").
"""

from __future__ import annotations

#: claim key → (the paper's sentence, the statistic that decides it)
TEXT: dict[str, tuple[str, str]] = {
    "C1": ("It performs better than autonomous exploration by random search or intrinsic motivation, and better "
           "than any socially guided exploration with any teacher.",
           "final mean error: SGIM-ACTS lowest mean, and below each other condition (one-sided Mann–Whitney)"),
    "C2": ("random exploration and SAGG-RIAC also perform well [...] mimicking and emulating a teacher who is expert "
           "in another kind of outcomes [...] leaves a high error rate.",
           "final throwing error: random and SAGG-RIAC each below each of the four placer conditions (Mann–Whitney)"),
    "C3": ("For placing, SGIM-ACTS makes less error than all other algorithms. [...] mimicking the teacher 2, and "
           "emulating teachers 2 and 3 enhances low error rates, while mimicking a teacher with correspondence "
           "problem (teacher 3) or an expert on another outcome (teacher 1) gives poor result.",
           "final placing error: SGIM-ACTS lowest and below each condition; each good placer condition below each "
           "poor one (Mann–Whitney)"),
    "C4": ("mimicry of teacher 3 [...] is seldom chosen by SGIM-ACTS. [...] his percentage of autonomous learning "
           "increases steadily.",
           "share of mimic:placer_miscorresponding below 1/7, autonomous share higher in the last quarter than in "
           "the first (one-sided Wilcoxon over seeds)"),
    "C5": ("he concentrates in the end more on placing, which are more difficult.",
           "share of placing goals in the last quarter above 1/2 (Wilcoxon)"),
    "C6": ("for the placing outcomes, he seldom requests help from the teacher 1 [...] he does not mimic teacher 3.",
           "among placing episodes: the thrower's strategies below 2/7, mimic:placer_miscorresponding below 1/7 "
           "(Wilcoxon)"),
    "C7": ("For throwing, SGIM-ACTS performs the best in terms of error rate and speed because it could find the "
           "right strategy.",
           "throwing error: SGIM-ACTS lowest mean and below each condition (Mann–Whitney), both at the end and in "
           "area under the curve (0 to the budget)"),
    "C8": ("for both outcomes, mimicry does not lead to important learning progress, and the error curve is almost "
           "flat.",
           "per outcome type, each mimic condition's fall in error from 1000 movements to the end below SAGG-RIAC's "
           "(Mann–Whitney) and at most half of it on average"),
    "C9": ("Teachers 2 and 3 are exactly the same with respect to the outcomes they demonstrate, and are emulated "
           "in the same proportion.",
           "SGIM-ACTS's shares of emulate:placer and emulate:placer_miscorresponding: two-sided Wilcoxon over seeds "
           "does not reject equality (p ≥ 0.05); ratio of the mean shares with a 95 % bootstrap interval"),
    "C10": ("For the throwing outcomes, he uses slightly more the autonomous exploration strategy [...] Mimicry "
            "and emulation of teacher 1 is also little used because autonomous learning learns quickly throwing "
            "outcomes.",
            "among throwing episodes: the autonomous share above each other strategy's (one-sided Wilcoxon), and "
            "the thrower's two strategies below 2/7"),
}
