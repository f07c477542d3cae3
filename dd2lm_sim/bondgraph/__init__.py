"""Bond-graph engine: model files, causality, derived forms and their generated code."""
