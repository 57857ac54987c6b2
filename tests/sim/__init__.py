"""Tests of flutter_env/sim (see tests/conftest.py for the shared fixtures)."""
