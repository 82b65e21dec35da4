"""The pipeline: the one configuration, the controller, the one step loop, the trace, a walk."""
