"""erodem post-processing: figures of the paper (Jin et al. 2023) from erodem runs, and the
parameter study. Entry points: scripts/post (figures), scripts/study (sweeps). docs/postprocessing.md."""
