"""Public testing helpers: import :mod:`consensus_verify.testing.strategies` in your own suite."""
