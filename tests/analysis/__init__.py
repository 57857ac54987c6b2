"""Tests of flutter_env/analysis (see tests/conftest.py for the shared fixtures)."""
