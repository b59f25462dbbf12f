"""The active loop: failed rollouts -> review (snippets or the whole rollout) -> corrections -> retrain.

docs/active.md describes the loop. Pure parts: `snippets` (windows from an uncertainty trace), `budgets` and
`rounds` (budgets and when a round closes), `methods` (Corrective, HIL, BC), `synthetic_review`. Database
parts: `round_store`, `review_store`, `collection_times`. Errors: `exceptions`. Imports no torch.
"""
