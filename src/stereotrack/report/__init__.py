"""The reproducible report of the paper's claims (``stereotrack report``)."""

from stereotrack.report.build import SECTIONS, build_report
from stereotrack.report.section import Section, markdown_table

__all__ = ["SECTIONS", "Section", "build_report", "markdown_table"]
