"""An arm from its model file next to a person: scenario, world, diagram, job, viewer, campaign."""
