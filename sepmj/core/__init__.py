"""Scenario schema and loading, errors, files and packaged paths: the bottom layer."""
