"""Database models, migrations and the episode store. Imports no other vrdagger package."""
