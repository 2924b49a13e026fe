"""Test configuration: hypothesis profiles (derandomized by default) and the matplotlib backend."""

import os

import matplotlib
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

settings.register_profile(
    "ci",
    derandomize=True,
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
# Random exploration on demand (HYPOTHESIS_PROFILE=explore); the README's test command and CI
# run the derandomized profile, so a green run is reproducible.
settings.register_profile("explore", max_examples=300, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
