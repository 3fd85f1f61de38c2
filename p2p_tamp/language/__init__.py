"""Language: goals from plain text, and the LLM proposer's prompts and answers."""
