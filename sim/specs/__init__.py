"""``roombactl test``: behavior specifications checked over many seeds.

Pipeline: validate (load and check specs) -> runner (plan runs, check expectations in
the run loop) -> report (text, JSON, JUnit, counterexamples, behavior coverage).
"""
