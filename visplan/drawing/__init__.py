"""Pictures of scenes, regions, plans and runs (matplotlib, Agg backend)."""
