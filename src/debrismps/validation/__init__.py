"""Validation cases against analytic solutions and experimental data (METHOD §6).

Each case runs at a resolution CI can afford, measures one error metric, compares it with a
stated tolerance and draws a figure. ``runner.run_validation`` runs them all.
"""
