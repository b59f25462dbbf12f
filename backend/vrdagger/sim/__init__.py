"""MuJoCo embodiments, tasks, batched rollouts and scene export/import."""
