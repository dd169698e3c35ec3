"""LLM backends' plumbing: the chat-completions client, prompts, output extraction, calls."""
