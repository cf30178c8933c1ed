"""Scene files shipped with visplan (installed as the package ``visplan._scenes``)."""
