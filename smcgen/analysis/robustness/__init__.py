"""smcgen robustness: the campaign (campaign.py), its runners and executors, and its report.

spec.py: what every run shares and what a sample is; runners.py: batch, vector, python;
vector.py: the vector runner's compiled plant; executors.py: local or Dask; report.py: the result.
"""

from .campaign import run_campaign
from .report import CampaignResult, text_report
from .runners import batch_available
from .spec import CampaignSpec, Sample, SampleResult, make_spec

__all__ = ["CampaignResult", "CampaignSpec", "Sample", "SampleResult", "batch_available", "make_spec", "run_campaign",
           "text_report"]
