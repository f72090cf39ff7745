"""The report's sections, one module each: its collect hooks and its blocks.

:mod:`ballscrew_opt.report.registry` lists them in the order they are printed;
:mod:`ballscrew_opt.report.section` says what a section module defines.
"""
