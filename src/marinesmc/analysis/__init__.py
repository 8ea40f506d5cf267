"""Reading results: metric records (:mod:`~marinesmc.analysis.metrics`), linearisation about an operating point
(:mod:`~marinesmc.analysis.linearize`) and plotting helpers (:mod:`~marinesmc.analysis.plotting`)."""
