"""The paper's figures and claims, as functions that return data (SI units)."""
