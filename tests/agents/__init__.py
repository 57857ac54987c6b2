"""Tests of flutter_env/agents (see tests/conftest.py for the shared fixtures)."""
