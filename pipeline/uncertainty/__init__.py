"""The uncertainty layer: the derived inputs resampled from the raw data's scatter, and the V&V 20 comparison.

``sets`` names the resampled sets without importing anything heavy (the rules read it at parse
time); ``resampling`` redraws each raw file and reruns its derivation through
``pipeline.derive.chain``; ``validation`` is the ASME V&V 20 comparison per phase. It imports the
kit and derivation layers, never ``pipeline.workflow``.
"""
