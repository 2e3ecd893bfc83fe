"""Figures and (later) the reproduction report."""
