"""The top layer: evaluation of saved runs, reports (tables, curves), benchmarks.

It may import anything; nothing in the library imports it.
"""
