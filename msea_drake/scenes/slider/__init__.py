"""The 1-DOF slider of the paper (Section V): scenario, world, diagram, job, viewer, campaign."""
