"""Scenario files shipped with visplan (installed as the package ``visplan._scenarios``)."""
