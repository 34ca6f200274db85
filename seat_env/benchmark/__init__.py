"""The benchmarks of ``seat-env benchmark``: the paper's tables, the controller fronts and the
clairvoyant limit, robustness on other plants, speed, integration accuracy and training speed
(one module each; the diagnosis benchmark lives in :mod:`seat_env.diagnosis.benchmark`)."""
