"""``Config``: every parameter of SGIM-ACTS in one frozen dataclass (SPEC §3), and the names of its strategies.

A strategy is named ``"random"``, ``"autonomous"``, ``"mimic:<teacher>"`` or ``"emulate:<teacher>"``
(``parse_strategy``); ``default_strategies`` is SGIM-ACTS's set for a list of teachers. A learner of sequences
(SGIM-PB, shared/design/PROCEDURES.md) also has ``"autonomous-procedures"`` and ``"procedure:<teacher>"`` (a
procedural teacher's decomposition); with procedural teachers, ``default_strategies`` is SGIM-PB's set.

[paper] marks a value the paper fixes; [unpublished] a value the paper never gave, chosen by us and
justified in ``docs/decisions.md``. The nine conditions of the paper differ only in ``strategies``.
Validation happens once, at construction, with messages that name the field and the accepted range.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from .checks import InvalidNumber, number

KINDS = ("random", "autonomous", "mimic", "emulate", "autonomous-procedures", "procedure")
SOCIAL = ("mimic", "emulate", "procedure")
PROCEDURAL = ("autonomous-procedures", "procedure")     # strategies that execute procedures (sgim.procedures)
INVERSE_MODELS = ("nn", "lwlr")
PROGRESS_FORMS = ("tanh", "cosh")        # sgim.outcome.progress
LWLR_DENSITIES = ("adaptive", "fixed")
PARTITIONS = ("shared", "per-strategy")
SPACE_CHOICES = ("interest", "random", "progress", "proportional", "flat")
POLICY_LEVELS = ("sgim", "imgep")
IMGEP_NOISE_ON = ("moved", "all")


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the field, the value and what is accepted."""

    def __init__(self, field_name: str, value: Any, accepted: str):
        self.field, self.value, self.accepted = field_name, value, accepted
        super().__init__(f"{field_name} = {value!r} is invalid: expected {accepted}")

    def __reduce__(self):
        return type(self), (self.field, self.value, self.accepted)      # survives a process boundary


@dataclass(frozen=True)
class Strategy:
    """A parsed strategy name: its kind and, for social strategies, the teacher."""

    name: str
    kind: str
    teacher: str = ""

    @property
    def social(self) -> bool:
        """Whether it asks a teacher."""
        return self.kind in SOCIAL

    @property
    def procedural(self) -> bool:
        """Whether its episodes execute procedures (pairs of sub-goals) rather than policies."""
        return self.kind in PROCEDURAL


def parse_strategy(name: object) -> Strategy:
    """``"mimic:placer"`` → Strategy("mimic:placer", "mimic", "placer"); ``ValueError`` for a bad name."""
    if not isinstance(name, str):
        raise ValueError(f"a strategy name is a string, got {name!r}")
    kind, sep, teacher = name.partition(":")
    if kind in ("random", "autonomous", "autonomous-procedures") and not sep:
        return Strategy(name, kind)
    if kind in SOCIAL and teacher and ":" not in teacher:
        return Strategy(name, kind, teacher)
    raise ValueError(f"unknown strategy {name!r}: valid names are 'random', 'autonomous', "
                     f"'mimic:<teacher>', 'emulate:<teacher>', 'autonomous-procedures' and 'procedure:<teacher>'")


def default_strategies(teacher_names: list[str], procedural: list[str] | tuple[str, ...] | None = None) -> list[str]:
    """SGIM-ACTS's strategy set: autonomous, then mimicry and emulation of each teacher. With ``procedural`` (the
    names among them of procedural teachers, possibly none) SGIM-PB's: mimicry and emulation of the others, then
    autonomous-procedures and ``procedure:<teacher>`` of each procedural teacher."""
    names = ["autonomous"]
    for teacher in teacher_names:
        if procedural is None or teacher not in procedural:
            names += [f"mimic:{teacher}", f"emulate:{teacher}"]
    if procedural is not None:
        names += ["autonomous-procedures", *(f"procedure:{teacher}" for teacher in procedural)]
    return names


def check_flat(space_choice: str, strategies: list[str] | tuple[str, ...]) -> None:
    """``ConfigError`` when the flat space is asked for with a social strategy (a teacher does not demonstrate
    in the flat space): the rule for an explicit strategy list and for the one a learner derives from its
    teachers."""
    if space_choice == "flat" and any(parse_strategy(s).social for s in strategies):
        raise ConfigError("space_choice", "flat", "'random' and 'autonomous' strategies only (a teacher does not "
                          "demonstrate in the flat space); set strategies")


def check_policy_level(policy_level: str, space_choice: str, strategies: list[str] | tuple[str, ...]) -> None:
    """``ConfigError`` unless the published IMGEP (``policy_level = "imgep"``) gets what it knows: random motor
    babbling (``["random"]``) or goal babbling (``["autonomous"]``) over modules chosen by a baselines' rule."""
    if policy_level != "imgep":
        return
    if list(strategies) not in (["random"], ["autonomous"]):
        raise ConfigError("strategies", list(strategies), "['random'] (random motor babbling) or ['autonomous'] "
                          "(goal babbling) with policy_level = 'imgep': the published IMGEP has no teachers")
    if list(strategies) == ["autonomous"] and space_choice == "interest":
        raise ConfigError("space_choice", space_choice, "'random', 'proportional', 'progress' or 'flat' with "
                          "policy_level = 'imgep' (its goals are chosen per module; 'interest' is SGIM-ACTS's)")


def _help(text: str, default: Any = dataclasses.MISSING, **kwargs: Any) -> Any:
    if default is dataclasses.MISSING:
        return field(metadata={"help": text}, **kwargs)
    return field(default=default, metadata={"help": text}, **kwargs)


@dataclass(frozen=True)
class Config:
    """Parameters of the SGIM-ACTS learner (all strategies, and every baseline by its strategy list)."""

    strategies: tuple[str, ...] | None = _help(
        "strategies to choose from: 'random', 'autonomous', 'mimic:<teacher>', 'emulate:<teacher>', and for a learner "
        "of sequences 'autonomous-procedures', 'procedure:<teacher>'; None = autonomous plus mimicry and emulation of "
        "every teacher given (SGIM-ACTS), plus the procedures with procedural teachers (SGIM-PB)", None)
    p1: float = _help("[paper] probability of mode 1 (random strategy, random goal)", 0.05)
    p2: float = _help("[paper] probability of mode 2 (pair by interest, goal uniform in its region)", 0.7)
    p3: float = _help("[paper] probability of mode 3 (pair by interest, goal near its worst goal)", 0.25)
    epsilon: float = _help("[paper] mimicry perturbation |θ_rand| < ε, in units of the policy box's half-width",
                           0.05)
    g_max: int = _help("[paper] a region splits once it holds more than g_max goals of one strategy", 10)
    alpha_p: float = _help("[paper] α_p, the progress sensitivity", 1000.0)
    kappa_random: float = _help("[paper] cost κ of random exploration", 1.0)
    kappa_autonomous: float = _help("[paper] cost κ of autonomous goal babbling", 1.0)
    kappa_mimic: float = _help("[paper] cost κ of mimicry (every teacher)", 2.0)
    kappa_emulate: float = _help("[paper] cost κ of emulation (every teacher)", 2.0)
    kappa_autonomous_procedures: float = _help("[ours] cost κ of autonomous exploration of procedures (as "
                                               "autonomous's)", 1.0)
    kappa_procedure: float = _help("[ours] cost κ of asking a procedural teacher (every teacher; as mimicry's)", 2.0)
    nb_actions: int = _help("[unpublished] nbA, movements per episode", 10)
    delta: int = _help("[unpublished] δ, interest = mean of the last δ progresses in a region (keep it below "
                       "g_max: see docs/decisions.md)", 6)
    n_split_candidates: int = _help("[unpublished] m, random split candidates tried per split", 30)
    mode3_spread: float = _help("[unpublished] mode 3's Gaussian σ, as a fraction of each dimension's range",
                                0.05)
    simplex_step: float = _help("[unpublished] size of the initial simplex around L⁻¹(τg), in units of the policy "
                                "box's half-width", 0.2)
    simplex_dim: int = _help("[unpublished] dimension k of the random subspace through L⁻¹(τg) the Nelder–Mead "
                             "simplex searches (k + 1 vertices; the policy dimension or more: the whole space)", 3)
    local_tolerance: float = _help("[unpublished] tol of the local/global rule, in normalised distance", 0.05)
    local_scale: float = _help("[unpublished] scale ('range') of the local/global rule's sigmoid", 1.0)
    inverse_model: str = _help("[unpublished] inverse model L⁻¹: 'nn' (nearest neighbour) or 'lwlr' "
                               "(Gaussian-kernel locally weighted linear regression)", "lwlr")
    k_neighbours: int = _help("[unpublished] k, neighbours of the LWLR inverse model", 10)
    lwlr_ridge: float = _help("[unpublished] ridge on LWLR's slopes (numerical stability; per kernel width with "
                              "lwlr_density = 'adaptive')", 1e-3)
    lwlr_policy_width: float = _help("[unpublished] LWLR's kernel width in policy space around the nearest "
                                     "neighbour's θ, in θ units (0: outcome-space kernel only); wider than a mimicry "
                                     "copy's distance from its demonstration (docs/decisions.md)", 0.15)
    lwlr_density: str = _help("[unpublished] how LWLR follows the memory's density: 'adaptive' (the k nearest "
                              "distinct outcomes, ridge relative to their spread) or 'fixed' (the k nearest stored "
                              "outcomes, copies included, absolute ridge; the earlier model)", "adaptive")
    lwlr_families: int = _help("[unpublished] families of policies the adaptive LWLR considers for a goal, keeping "
                               "the one that reaches it best (1: the nearest neighbour's family only; "
                               "docs/decisions/engine.md)", 3)
    progress: str = _help("[unpublished] reading of the progress formula's sig: 'tanh' (the logistic its name "
                          "denotes: 2·logistic − 1, bounded by 1) or 'cosh' (as printed: grows as e^|x|); "
                          "docs/decisions/engine.md", "tanh")
    max_length: int | None = _help("[ours] longest sequence of primitives the learner executes (an environment "
                                   "that executes sequences declares its own max_length): None = the "
                                   "environment's, 1 = single primitives (docs/decisions/procedures.md)", None)
    length_penalty: float = _help("[ours] a stored solution of length L costs J · length_penalty^(L − 1) when L⁻¹ "
                                  "and P⁻¹ choose among solutions (SGIM-PB's complexity cost; its value is not "
                                  "known here)", 1.2)
    procedure_spread: float = _help("[ours] σ of the Gaussian perturbation of a procedure's sub-goals, as a "
                                    "fraction of each dimension's range", 0.05)
    min_region_width: float = _help("[unpublished] no region is cut narrower than this fraction of its outcome "
                                    "space's width in the cut dimension (docs/decisions/engine.md)", 0.01)
    partition: str = _help("interest mapping: 'shared' (one tree per outcome space for all strategies, as "
                           "in SPEC) or 'per-strategy' (one tree per outcome space and strategy)", "shared")
    # -- strategy level of the goal-exploration baselines (sgim.space_choice; issue 15) ---------------------
    space_choice: str = _help("how the strategy level chooses a goal's outcome space: 'interest' (SGIM-ACTS's "
                              "three modes), 'random' (uniformly), 'proportional' (in proportion to each space's "
                              "|moving average of progress|, uniformly with probability space_epsilon: the "
                              "published active model babbling), 'progress' (ε-greedy: the most interesting space, "
                              "an earlier reading) or 'flat' (one space concatenating every outcome); all but "
                              "'interest' draw the goal uniformly in the space and the strategy uniformly",
                              "interest")
    space_epsilon: float = _help("[baselines' default] ε of space_choice 'proportional' and 'progress': share of "
                                 "uniform choices", 0.2)
    space_progress_rate: float = _help("[baselines' default] rate of the spaces' moving average of progress",
                                       1 / 200)
    space_progress_window: int = _help("[baselines' code] a goal's progress compares it with the nearest of the "
                                       "last this many goals of its space", 1000)
    # -- the published goal-exploration algorithm as a policy level of its own (sgim.imgep; issue 25) ---------
    policy_level: str = _help("'sgim' (SGIM-ACTS's episodes of nb_actions movements, SPEC §3) or 'imgep' (the "
                              "published IMGEP's decisions: per-module databases, explorations around the nearest "
                              "θ and one exploitation per goal, sgim.imgep)", "sgim")
    imgep_explorations: int = _help("[baselines' default] IMGEP: exploration movements per goal (flat random goal "
                                    "babbling: 1, as published)", 4)
    imgep_noise: float = _help("[baselines' default] IMGEP: σ of the exploration's Gaussian noise, in units of the "
                               "policy box's half-width", 0.05)
    imgep_noise_on: str = _help("[baselines' default] IMGEP: the weights the noise perturbs: 'moved' (those from "
                                "the time step at which the stored movement first moved the module's object: the "
                                "published SSPM) or 'all'", "moved")
    imgep_random: float = _help("[baselines' default] IMGEP: share of decisions that are one random movement", 0.1)
    imgep_bootstrap: int = _help("[baselines' default] IMGEP: the first movements are random", 10)
    imgep_move_threshold: float = _help("[baselines' code] IMGEP 'moved' noise: an object moved at the first sample "
                                        "whose first coordinate differs from the previous sample's by more than "
                                        "this", 0.01)

    def __post_init__(self) -> None:
        if self.strategies is not None:
            if isinstance(self.strategies, str) or not hasattr(self.strategies, "__iter__"):
                raise ConfigError("strategies", self.strategies, "a list of strategy names")
            names = tuple(self.strategies)
            if not names:
                raise ConfigError("strategies", list(names), "at least one strategy")
            for name in names:
                try:
                    parse_strategy(name)
                except ValueError as exc:
                    raise ConfigError("strategies", list(names), str(exc)) from None
            if len(set(names)) != len(names):
                raise ConfigError("strategies", list(names), "each strategy at most once")
            object.__setattr__(self, "strategies", names)
        for name in ("p1", "p2", "p3"):
            _number(self, name, low=0.0, high=1.0, accepted="a probability in [0, 1]")
        total = self.p1 + self.p2 + self.p3
        if abs(total - 1.0) > 1e-9:
            raise ConfigError("p1 + p2 + p3", round(total, 12), "probabilities summing to 1")
        _number(self, "epsilon", low=0.0, high=1.0)
        for name in ("alpha_p", "kappa_random", "kappa_autonomous", "kappa_mimic", "kappa_emulate",
                     "kappa_autonomous_procedures", "kappa_procedure", "mode3_spread", "local_scale",
                     "procedure_spread"):
            _number(self, name, low=0.0, low_open=True)
        for name in ("g_max", "nb_actions", "delta", "n_split_candidates", "k_neighbours", "simplex_dim",
                     "lwlr_families"):
            _number(self, name, low=1, integer=True)
        _number(self, "simplex_step", low=0.0, high=2.0, low_open=True)
        _number(self, "local_tolerance", low=0.0, high=1.0)
        for name in ("lwlr_ridge", "lwlr_policy_width"):
            _number(self, name, low=0.0)
        _number(self, "min_region_width", low=0.0, high=0.5, high_open=True)
        if self.max_length is not None:
            _number(self, "max_length", low=1, integer=True)
        _number(self, "length_penalty", low=1.0)
        for name, choices in (("inverse_model", INVERSE_MODELS), ("lwlr_density", LWLR_DENSITIES),
                              ("progress", PROGRESS_FORMS), ("partition", PARTITIONS),
                              ("space_choice", SPACE_CHOICES)):
            if getattr(self, name) not in choices:
                raise ConfigError(name, getattr(self, name), f"one of {', '.join(map(repr, choices))}")
        _number(self, "space_epsilon", low=0.0, high=1.0, accepted="a probability in [0, 1]")
        _number(self, "space_progress_rate", low=0.0, high=1.0, low_open=True)
        for name in ("space_progress_window", "imgep_explorations"):
            _number(self, name, low=1, integer=True)
        _number(self, "imgep_bootstrap", low=0, integer=True)
        _number(self, "imgep_random", low=0.0, high=1.0, accepted="a probability in [0, 1]")
        for name in ("imgep_noise", "imgep_move_threshold"):
            _number(self, name, low=0.0)
        for name, choices in (("policy_level", POLICY_LEVELS), ("imgep_noise_on", IMGEP_NOISE_ON)):
            if getattr(self, name) not in choices:
                raise ConfigError(name, getattr(self, name), f"one of {', '.join(map(repr, choices))}")
        check_flat(self.space_choice, self.strategies or ())
        if self.strategies is not None:
            check_policy_level(self.policy_level, self.space_choice, self.strategies)

    def kappa(self, kind: str) -> float:
        """The cost κ of a strategy kind."""
        return getattr(self, f"kappa_{kind.replace('-', '_')}")

    def replace(self, **changes: Any) -> Config:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain values (lists, numbers, strings) for TOML/JSON records."""
        out = dataclasses.asdict(self)
        if out["strategies"] is not None:
            out["strategies"] = list(out["strategies"])
        return out

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Config:
        """Build from plain values; unknown keys are rejected with the list of valid ones."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(unknown[0], values[unknown[0]], f"a Config field: one of {', '.join(sorted(known))}")
        return cls(**values)

    @classmethod
    def field_help(cls) -> dict[str, str]:
        """One line of help per field."""
        return {f.name: f.metadata.get("help", "") for f in dataclasses.fields(cls)}


def _number(config: Config, name: str, **bounds: Any) -> None:
    """``sgim.checks.number`` on a field, as a ``ConfigError`` (which names the field, the value and the range)."""
    try:
        number(getattr(config, name), name, **bounds)
    except InvalidNumber as exc:
        raise ConfigError(name, exc.value, exc.expected) from None
