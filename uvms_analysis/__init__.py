"""Analysis of recorded UVMS runs: bag reading, metrics, figures, case comparison and replay."""
