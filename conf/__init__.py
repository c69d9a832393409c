"""The Hydra configs, shipped in the wheel as the package `duckdrive_conf` (pyproject.toml).

Hydra reads them through `pkg://duckdrive_conf` (driving/commands/__init__.py); its
package source counts a folder as a package only where this file exists.
"""
