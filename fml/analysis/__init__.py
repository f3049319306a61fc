"""Analysis of episode tables: metrics, curves, model error. Reads tables, never agents."""
