"""The world: the scenario model, its files (TOML, YAML, JSON) and the registry of built-in
scenarios."""
