"""Campaigns of simulated episodes: their conditions, running them, and labelling their rows.

:mod:`~learning.campaign.conditions` reads a campaign config (TOML) and
draws each episode's conditions from it, seeded; :mod:`~learning.campaign.runner`
runs the episodes in parallel (local processes or Dask) into parquet
batches that resume after a crash; :mod:`~learning.campaign.labels` turns
an episode's log into labelled rows (Z, and Y1..Y3 from ground truth) and
splits episodes into train, validation and test. The readings a learned
model takes are the paper's x1..x6 and the commanded speed x7
(:func:`limits_with_speed`, from the robot's measurements).
"""

from learning.campaign.conditions import (
                                          CampaignConfig,
                                          Conditions,
                                          InvalidCampaignError,
                                          episode_conditions,
                                          load_campaign_config,
)
from learning.campaign.labels import factor_labels, fall_labels, split_by_episode
from learning.campaign.runner import CampaignMismatchError, load_logs, load_manifest, run_campaign
from robot.episode.measurements import limits_with_speed

__all__ = [
    "CampaignConfig",
    "CampaignMismatchError",
    "Conditions",
    "InvalidCampaignError",
    "episode_conditions",
    "factor_labels",
    "fall_labels",
    "limits_with_speed",
    "load_campaign_config",
    "load_logs",
    "load_manifest",
    "run_campaign",
    "split_by_episode",
]
