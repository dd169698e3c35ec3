"""The LLM backends of the six modules (DESIGN.md section 3), and the hybrid filter."""
