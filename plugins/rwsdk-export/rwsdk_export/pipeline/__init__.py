"""The batch pipeline behind ``rwsdk run PIPELINE.toml``: read -> canonicalize -> retarget -> augment -> replay -> export."""

from rwsdk_export.pipeline.config import PipelineConfig, load_config
from rwsdk_export.pipeline.runner import run_pipeline

__all__ = ["PipelineConfig", "load_config", "run_pipeline"]
