"""Campaigns: many independent jobs (rollouts, design variants) run serially or on Ray."""

from calfarm_kin.campaign.runner import (
    DEFAULT_RETRIES,
    CampaignResult,
    Job,
    JobRecord,
    run_campaign,
)

__all__ = ["DEFAULT_RETRIES", "CampaignResult", "Job", "JobRecord", "run_campaign"]
