"""Bond-graph engine: model files → causality → equations → forms."""
from .causality import Causality, assign_causality
from .equations import Dae, derive
from .model import (DEFAULT_MODEL_FILE, BondGraph, ModelError, bind_parameters, load_model,
                    model_from_dict)

__all__ = ["BondGraph", "Causality", "Dae", "DEFAULT_MODEL_FILE", "ModelError",
           "assign_causality", "bind_parameters", "derive", "load_model", "model_from_dict"]
