"""Evaluation at scale: suites of scenarios (the paper's, the Imazu problem, random
encounters), COLREGS compliance, parallel and distributed runs, reports and plots."""
