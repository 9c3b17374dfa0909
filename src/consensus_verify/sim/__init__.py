"""Simulators: :mod:`~consensus_verify.sim.networked` (sampled networks with delay,
loss and noise) and :mod:`~consensus_verify.sim.event_triggered` (continuous-time
agents with exactly located triggering events)."""
