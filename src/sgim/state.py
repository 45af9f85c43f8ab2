"""A learner's complete state as numpy arrays plus JSON: what a checkpoint holds.

Saved with ``np.savez`` and loaded with ``allow_pickle=False``, next to a JSON file, so a checkpoint from
someone else can never execute code. The state covers memory, interest mapping, records, movement count
and the random generator, so a restored learner continues exactly as the original would have.
"""

from __future__ import annotations

import numpy as np

from .learner import SGIMACTS
from .outcome import mapping_state, restore_mapping

TEXT_COLUMNS = ("condition", "strategy", "teacher", "outcome_space", "selected_space")


def learner_state(learner: SGIMACTS) -> tuple[dict[str, np.ndarray], dict]:
    """(arrays, meta) capturing the learner exactly."""
    arrays, tree_meta = mapping_state(learner.mapping)
    arrays = {f"mapping_{k}": v for k, v in arrays.items()}
    arrays["memory_thetas"] = learner.memory.thetas.view().copy()
    for name, index in learner.memory.index.items():
        arrays[f"memory_{name}_points"] = index.points.view().copy()
        arrays[f"memory_{name}_ids"] = index.ids.view().copy()
    records = learner._records
    for column, values in records.items():
        if column not in TEXT_COLUMNS:
            arrays[f"record_{column}"] = np.asarray(values, dtype=float if column.startswith(("goal", "gamma", "pro"))
                                                    else np.int64)
    meta = {
        "condition": learner.condition, "seed_label": learner.seed_label, "movements": learner.movements,
        "strategies": [s.name for s in learner.strategies], "spaces": list(learner.memory.index),
        "rng": learner.rng.bit_generator.state, "nonfinite": learner.env.nonfinite,
        "warned": learner.env._warned, "mapping": tree_meta,
        "records": {column: records[column] for column in TEXT_COLUMNS},
    }
    if learner.space_level is not None:
        space_arrays, meta["space_average"] = learner.space_level.state()
        arrays.update({f"space_{k}": v for k, v in space_arrays.items()})
    return arrays, meta


def restore_learner(learner: SGIMACTS, arrays: dict[str, np.ndarray], meta: dict) -> SGIMACTS:
    """Load a saved state into a freshly built learner (same environment, teachers and config)."""
    if [s.name for s in learner.strategies] != meta["strategies"] or list(learner.memory.index) != meta["spaces"]:
        raise ValueError("the checkpoint was made by a learner with other strategies or outcome spaces")
    learner.condition, learner.seed_label, learner.movements = meta["condition"], meta["seed_label"], meta["movements"]
    learner.rng.bit_generator.state = meta["rng"]
    learner.env.nonfinite, learner.env._warned = meta["nonfinite"], meta["warned"]
    memory = learner.memory
    memory.thetas.extend(arrays["memory_thetas"])
    for name, index in memory.index.items():
        index.points.extend(arrays[f"memory_{name}_points"])
        index.ids.extend(arrays[f"memory_{name}_ids"])
        index.rebuild()
    restore_mapping(learner.mapping, {k[len("mapping_"):]: v for k, v in arrays.items() if k.startswith("mapping_")},
                    meta["mapping"])
    if learner.space_level is not None:
        learner.space_level.restore({k[len("space_"):]: v for k, v in arrays.items() if k.startswith("space_")},
                                    meta["space_average"])
    for column in learner._records:
        learner._records[column] = (list(meta["records"][column]) if column in TEXT_COLUMNS
                                    else arrays[f"record_{column}"].tolist())
    return learner
