"""Tests of flutter_env/model (see tests/conftest.py for the shared fixtures)."""
