"""splash: grain tracking (PTV) and the DEM of wind-blown sand, with gamma(13d +- 5d) and its
95 % intervals, from Python (docs/python.md).

The functions run the same C++ code as the ``splash`` command, in-process, with the same options
(keyword arguments named like the command's TOML keys) and the same error messages; their
results come back as numpy arrays and pandas DataFrames.

    import splash
    f = splash.locate(image, channel=1, dark_particles=True)        # one frame
    t = splash.track("frames/", calibration="calibration.toml")    # detections, tracks, samples
    g = splash.gamma(t.samples)                                    # gamma with its intervals
"""

from . import dem
from ._core import (ConfigError, DataError, SplashError, SplashWarning, config_keys,
                    read_table)
from ._splash import __version__, git_revision
from .statistics import GammaResult, GammaRun, gamma, read_gamma
from .synthetic import SynthResult, read_synth, synth
from .tracking import TrackResult, batch, imread, link, locate, read_track, track

__all__ = [
    "ConfigError", "DataError", "SplashError", "SplashWarning", "GammaResult", "GammaRun",
    "SynthResult", "TrackResult", "__version__", "batch", "config_keys", "dem", "gamma",
    "git_revision", "imread", "link", "locate", "read_gamma", "read_synth", "read_table", "read_track",
    "synth", "track",
]
