"""Templates compiled ahead of time (symkin/codegen/template_modules.py); regenerate with `python -m symkin.robots.refresh`."""
