"""Recordings, video, figures and reports: they only consume results."""
