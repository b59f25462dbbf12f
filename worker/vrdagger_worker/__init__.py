"""Celery app and thin task wrappers around vrdagger: queues, retries, progress; no domain logic here."""
