"""flutter_env: high-fidelity fin–actuator flutter model and environments for active suppression."""

__version__ = "0.9.0"
