"""Ride-comfort evaluation from logs: ISO 2631-1 frequency weighting, metrics, reports and plots."""
