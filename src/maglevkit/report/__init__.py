"""Figures, tables and reports from the experiments' data; no physics lives here."""
