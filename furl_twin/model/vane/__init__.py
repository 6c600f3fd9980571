"""Tail vane aerodynamics models."""
