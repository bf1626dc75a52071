"""The packages of the wheel: every package under ``symkin/``, and the top-level ``templates/``
installed as ``symkin/_templates/`` (where :func:`symkin.codegen.render.template_root` finds it).

Everything else (name, version, dependencies, console script) is in ``pyproject.toml``.
"""
from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["symkin", "symkin.*"]) + ["symkin._templates"],
    package_dir={"symkin._templates": "templates"},
    package_data={"symkin": ["robots/*.yaml"], "symkin._templates": ["*.j2"]},
)
