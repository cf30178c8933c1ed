"""The PyBullet surveillance testbed (paper section 6). Imports visplan, never the reverse."""
