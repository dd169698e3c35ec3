"""PSALM-V: induce the action semantics of a planning domain by acting in an environment."""
