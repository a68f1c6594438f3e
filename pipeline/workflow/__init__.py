"""The workflow glue: the validated configuration (``config``) and the Snakemake jobs' harness (``jobs``).

The rules (``workflow/rules/*.smk``) and their scripts (``workflow/scripts/``) are its users; it
may import every other layer, and none imports it.
"""
