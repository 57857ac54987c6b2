"""Tests of flutter_env/cli (see tests/conftest.py for the shared fixtures)."""
