"""Tooling over the registry: run specifications (pydantic), descriptions of registered names,
progress reports, argument types shared by the commands.

It may import the registry, the building blocks, the core and the base.
"""
