"""What every chapter shares: strict JSON, read-only arrays, verdicts and the
reproduce ``Row``, YAML sources and the scenario-kind registry."""
