"""Named problem definitions (TOML), shipped with the package as tens_ocp.problems."""
