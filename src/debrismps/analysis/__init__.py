"""Measurements on a particle state: surge front, profiles, gauges."""
