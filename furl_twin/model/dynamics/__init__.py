"""Yaw/furl dynamics models."""
