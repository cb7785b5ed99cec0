"""The baselines SCFABRIK is measured against (§1 Table I, §2.2, §2.3, §3.1).

Traditional FABRIK (fabrik), the paper's geometric iteration alone (improved), the
two-layer FABRIK (two_layer), damped least squares (dls) and Drake IK (drake_ik).
"""
