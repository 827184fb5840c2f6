"""Robot models as data: loading a model file and preparing its collision geometry."""
