"""Tests of flutter_env/envs (see tests/conftest.py for the shared fixtures)."""
