"""Study "accuracy" (docs/accuracy.md): every cheaper way to shade against the analytic truth,
timed; its variants, metrics, Pareto fronts and summary."""
