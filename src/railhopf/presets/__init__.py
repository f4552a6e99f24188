"""Built-in parameter presets (TOML files beside this module)."""
