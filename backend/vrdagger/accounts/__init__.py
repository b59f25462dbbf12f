"""Accounts: who may sign in (users, argon2 password hashes), how a signed-in client proves it (cookie sessions,
headset sessions, bearer tokens), headset pairing codes, login rate limits, and what each role may do.

Below the web app: the API's dependencies (api/auth_deps.py) and the `vrdagger users` command both use it.
"""
