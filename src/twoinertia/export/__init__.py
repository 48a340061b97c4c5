"""Deployment: C99 sources and FMI 2.0 co-simulation FMUs of the models."""
