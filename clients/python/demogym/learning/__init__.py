"""Learning tools (docs/design.md §1.1, §7, §8): `policies` (numpy MLPs,
`evaluate`, `evaluate_remote`), `dagger` (the CLI's DAgger loop), `sysid`
(identification over the CLI) and `statistics` (Wilson intervals, rliable's
aggregates, the seeded bootstrap)."""
