"""The PSALM-V induction loop and its six modules."""
