"""Diffusion policy with MC-dropout uncertainty (docs/policy.md).

from vrdagger.policy.configuration_diffusion import DiffusionConfig
from vrdagger.policy.modeling_diffusion import DiffusionPolicy
from vrdagger.policy.mc_dropout import MCDropoutScorer
from vrdagger.policy.training import train
from vrdagger.policy.evaluation import evaluate
from vrdagger.policy.checkpoint import load_policy
from vrdagger.policy.jobs.train import train_job    # the jobs the CLI and the Celery tasks run
"""
